#!/usr/bin/env python3
"""Measures how Mitsuba 3.9.1's RGB variant (scalar_rgb) turns <spectrum>
properties into RGB, and writes the answers as a table that penumbra's tests
replay (tests/spectra.rs):

    python3 -m compare.probe_spectra     # writes tests/data/mitsuba-spectra.txt
                                         # (and tests/data/ramp.spd)

Each spectrum element is loaded by Mitsuba inside an object that reads it in
one role, and the RGB Mitsuba made of it is read back with `mi.traverse`:

    reflectance   <bsdf type="diffuse">, parameter 'reflectance.value'
    emission      <emitter type="area">, parameter 'radiance.value'
    unbounded     <bsdf type="conductor">, parameter 'eta.value'

Blackbody spectra cannot be evaluated by Mitsuba's RGB variants ("Not
implemented for non-spectral modes"), so for them the answer is what its
spectral variant renders: a scalar_spectral render of a `constant` emitter
of that radiance seen by the camera, averaged over all pixels (the mean of
SPP x PIXELS spectral samples; its standard error is written beside it).

Format, one record per line:
    spectrum ROLE <xml>          the element, as the scene file gives it
    rgb r g b                    Mitsuba's RGB of it
    spectral r g b sr sg sb      blackbody: the spectral render's mean and
                                 the standard error of that mean
"""
import os

import numpy as np

import mitsuba as mi

from compare import common
from compare.probe_textures import fnum, load_string

DATA = os.path.join(common.REPO, "tests", "data")

WHITE = (
    "400:0.343, 404:0.445, 408:0.551, 412:0.624, 416:0.665, 420:0.687, 424:0.708, 428:0.723, "
    "432:0.715, 436:0.71, 440:0.745, 444:0.758, 448:0.739, 452:0.767, 456:0.777, 460:0.765, "
    "464:0.751, 468:0.745, 472:0.748, 476:0.729, 480:0.745, 484:0.757, 488:0.753, 492:0.75, "
    "496:0.746, 500:0.747, 504:0.735, 508:0.732, 512:0.739, 516:0.734, 520:0.725, 524:0.721, "
    "528:0.733, 532:0.725, 536:0.732, 540:0.743, 544:0.744, 548:0.748, 552:0.728, 556:0.716, "
    "560:0.733, 564:0.726, 568:0.713, 572:0.74, 576:0.754, 580:0.764, 584:0.752, 588:0.736, "
    "592:0.734, 596:0.741, 600:0.74, 604:0.732, 608:0.745, 612:0.755, 616:0.751, 620:0.744, "
    "624:0.731, 628:0.733, 632:0.744, 636:0.731, 640:0.712, 644:0.708, 648:0.729, 652:0.73, "
    "656:0.727, 660:0.707, 664:0.703, 668:0.729, 672:0.75, 676:0.76, 680:0.751, 684:0.739, "
    "688:0.724, 692:0.73, 696:0.74, 700:0.737"
)
RED = (
    "400:0.04, 404:0.046, 408:0.048, 412:0.053, 416:0.049, 420:0.05, 424:0.053, 428:0.055, "
    "432:0.057, 436:0.056, 440:0.059, 444:0.057, 448:0.061, 452:0.061, 456:0.06, 460:0.062, "
    "464:0.062, 468:0.062, 472:0.061, 476:0.062, 480:0.06, 484:0.059, 488:0.057, 492:0.058, "
    "496:0.058, 500:0.058, 504:0.056, 508:0.055, 512:0.056, 516:0.059, 520:0.057, 524:0.055, "
    "528:0.059, 532:0.059, 536:0.058, 540:0.059, 544:0.061, 548:0.061, 552:0.063, 556:0.063, "
    "560:0.067, 564:0.068, 568:0.072, 572:0.08, 576:0.09, 580:0.099, 584:0.124, 588:0.154, "
    "592:0.192, 596:0.255, 600:0.287, 604:0.349, 608:0.402, 612:0.443, 616:0.487, 620:0.513, "
    "624:0.558, 628:0.584, 632:0.62, 636:0.606, 640:0.609, 644:0.651, 648:0.612, 652:0.61, "
    "656:0.65, 660:0.638, 664:0.627, 668:0.62, 672:0.63, 676:0.628, 680:0.642, 684:0.639, "
    "688:0.657, 692:0.639, 696:0.635, 700:0.642"
)
GREEN = (
    "400:0.092, 404:0.096, 408:0.098, 412:0.097, 416:0.098, 420:0.095, 424:0.095, 428:0.097, "
    "432:0.095, 436:0.094, 440:0.097, 444:0.098, 448:0.096, 452:0.101, 456:0.103, 460:0.104, "
    "464:0.107, 468:0.109, 472:0.112, 476:0.115, 480:0.125, 484:0.14, 488:0.16, 492:0.187, "
    "496:0.229, 500:0.285, 504:0.343, 508:0.39, 512:0.435, 516:0.464, 520:0.472, 524:0.476, "
    "528:0.481, 532:0.462, 536:0.447, 540:0.441, 544:0.426, 548:0.406, 552:0.373, 556:0.347, "
    "560:0.337, 564:0.314, 568:0.285, 572:0.277, 576:0.266, 580:0.25, 584:0.23, 588:0.207, "
    "592:0.186, 596:0.171, 600:0.16, 604:0.148, 608:0.141, 612:0.136, 616:0.13, 620:0.126, "
    "624:0.123, 628:0.121, 632:0.122, 636:0.119, 640:0.114, 644:0.115, 648:0.117, 652:0.117, "
    "656:0.118, 660:0.12, 664:0.122, 668:0.128, 672:0.132, 676:0.139, 680:0.144, 684:0.146, "
    "688:0.15, 692:0.152, 696:0.157, 700:0.159"
)

# (role, value attribute or None for the .spd file) -- the spectra of the table.
SPECTRA = [
    ("reflectance", "0.5"),  # uniform: its constant
    ("emission", "0.5"),  # uniform emission: 0.5 * M (1, 1, 1)
    ("unbounded", "1.5"),
    ("reflectance", "400:0.5, 700:0.5"),  # flat over part of the range
    ("emission", "360:1, 830:1"),  # flat over the whole range
    ("reflectance", "400:0.1, 500:0.2, 600:0.3, 700:0.4"),  # a ramp
    ("emission", "400:0.1, 500:0.2, 600:0.3, 700:0.4"),
    ("unbounded", "400:0.1, 500:0.2, 600:0.3, 700:0.4"),
    ("reflectance", "400:2, 700:2"),  # clamped to 1
    ("unbounded", "400:2, 700:2"),  # not clamped
    ("reflectance", "540:0, 550:1, 560:0"),  # out of gamut: clamped to [0, 1]
    ("emission", "540:0, 550:1, 560:0"),  # out of gamut: clamped to >= 0
    ("reflectance", "400:0.78, 500:0.78, 600:0.78, 700:0.78"),  # cbox 'light'
    ("reflectance", WHITE),  # cbox 'white' (measured)
    ("reflectance", RED),  # cbox 'red'
    ("reflectance", GREEN),  # cbox 'green'
    ("emission", "400:0, 500:8, 600:15.6, 700:18.4"),  # cbox light
    ("reflectance", "380:0.2 420.5:0.25 455:0.1 510:0.6 610:0.3 705:0.9 780:0.4"),  # irregular, spaces
    ("reflectance", None),  # ramp.spd
    ("emission", None),
]

OBJECTS = {
    "reflectance": ('<bsdf version="3.0.0" type="diffuse">{}</bsdf>', "reflectance", "reflectance.value"),
    "emission": ('<emitter version="3.0.0" type="area">{}</emitter>', "radiance", "radiance.value"),
    "unbounded": ('<bsdf version="3.0.0" type="conductor">{}</bsdf>', "eta", "eta.value"),
}

SPD = """# A test spectrum in Mitsuba's .spd format: wavelength (nm) value
# (a comment line, an empty line and a trailing comment follow)

380 0.05
450 0.35
520 0.60   # peak
600 0.25
700 0.15
780 0.10
"""

BLACKBODY_TEMPERATURES = [3000.0, 6500.0]


def spectrum_records():
    out = []
    for role, value in SPECTRA:
        template, name, key = OBJECTS[role]
        if value is None:
            element = f'<spectrum name="{name}" filename="ramp.spd"/>'
        else:
            element = f'<spectrum name="{name}" value="{value}"/>'
        obj = load_string(template.format(element))
        c = np.array(mi.traverse(obj)[key], dtype=np.float64).ravel()
        if c.size == 1:
            c = np.repeat(c, 3)
        out.append(f"spectrum {role} {element}")
        out.append("rgb " + " ".join(fnum(x) for x in c[:3]))
    return out


def blackbody_records(spp=256, size=64):
    mi.set_variant("scalar_spectral")
    out = []
    for t in BLACKBODY_TEMPERATURES:
        scene = mi.load_dict({
            "type": "scene",
            "integrator": {"type": "path", "max_depth": 1},
            "sensor": {
                "type": "perspective",
                "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"}},
                "sampler": {"type": "independent", "sample_count": spp},
            },
            "env": {"type": "constant", "radiance": {"type": "blackbody", "temperature": t}},
        })
        img = np.array(mi.render(scene, spp=spp), dtype=np.float64)[:, :, :3].reshape(-1, 3)
        mean = img.mean(axis=0)
        stderr = img.std(axis=0, ddof=1) / np.sqrt(img.shape[0])
        element = f'<spectrum type="blackbody" name="radiance"><float name="temperature" value="{t:g}"/></spectrum>'
        out.append(f"spectrum emission {element}")
        out.append("spectral " + " ".join(fnum(x) for x in (*mean, *stderr)))
    mi.set_variant("scalar_rgb")
    return out


def main():
    mi.set_variant("scalar_rgb")
    with open(os.path.join(DATA, "ramp.spd"), "w") as f:
        f.write(SPD)
    lines = [
        "# Mitsuba 3.9.1 answers, written by compare/probe_spectra.py; see its docstring.",
        *spectrum_records(),
        *blackbody_records(),
    ]
    with open(os.path.join(DATA, "mitsuba-spectra.txt"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {len(lines)} lines to tests/data/mitsuba-spectra.txt")


if __name__ == "__main__":
    main()
