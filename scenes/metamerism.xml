<?xml version="1.0" encoding="utf-8"?>
<!-- Metamerism (issue 20). Written by `python3 -m compare.metamerism`
     (see its docstring); do not edit by hand.

     Two diffuse patches, A (left) a flat grey rho_A = 0.5 and B (right)
     rho_B = rho_A + m with m a metameric black under D65 (XYZ of m under
     D65 zero in Mitsuba's conversion), so both have the same linear sRGB:
       Mitsuba 3.9.1 spectrum_list_to_srgb (reflectance, d65):
         A (0.499492, 0.499436, 0.499401)
         B (0.499492, 0.499436, 0.499401)
         max |A - B| = 6.9e-07
     They are lit by one directional light of irradiance spectra/$light.spd:
     light=d65 (default): D65, both patches look the same in RGB and in
     spectral rendering; light=lines: two narrow bands at 450 and 610 nm,
     where m is -0.414 and +0.438: in spectral rendering B is redder than A,
     in RGB rendering they stay the same. Direct light only (max_depth 2; the
     patches are coplanar, so there is no interreflection anyway), box
     filter, 128x64, black background. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="light" value="d65"/>

    <integrator type="path">
        <integer name="max_depth" value="2"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/>
            <integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="directional">
        <vector name="direction" x="0" y="-0.5" z="-1"/>
        <spectrum name="irradiance" filename="spectra/$light.spd"/>
    </emitter>

    <shape type="rectangle" id="patch-a">
        <transform name="to_world">
            <scale x="0.6" y="0.6"/>
            <translate x="-0.7"/>
        </transform>
        <bsdf type="diffuse">
            <spectrum name="reflectance" value="360:0.5, 365:0.5, 370:0.5, 375:0.5, 380:0.5, 385:0.5, 390:0.5, 395:0.5, 400:0.5, 405:0.5, 410:0.5, 415:0.5, 420:0.5, 425:0.5, 430:0.5, 435:0.5, 440:0.5, 445:0.5, 450:0.5, 455:0.5, 460:0.5, 465:0.5, 470:0.5, 475:0.5, 480:0.5, 485:0.5, 490:0.5, 495:0.5, 500:0.5, 505:0.5, 510:0.5, 515:0.5, 520:0.5, 525:0.5, 530:0.5, 535:0.5, 540:0.5, 545:0.5, 550:0.5, 555:0.5, 560:0.5, 565:0.5, 570:0.5, 575:0.5, 580:0.5, 585:0.5, 590:0.5, 595:0.5, 600:0.5, 605:0.5, 610:0.5, 615:0.5, 620:0.5, 625:0.5, 630:0.5, 635:0.5, 640:0.5, 645:0.5, 650:0.5, 655:0.5, 660:0.5, 665:0.5, 670:0.5, 675:0.5, 680:0.5, 685:0.5, 690:0.5, 695:0.5, 700:0.5, 705:0.5, 710:0.5, 715:0.5, 720:0.5, 725:0.5, 730:0.5, 735:0.5, 740:0.5, 745:0.5, 750:0.5, 755:0.5, 760:0.5, 765:0.5, 770:0.5, 775:0.5, 780:0.5, 785:0.5, 790:0.5, 795:0.5, 800:0.5, 805:0.5, 810:0.5, 815:0.5, 820:0.5, 825:0.5, 830:0.5"/>
        </bsdf>
    </shape>
    <shape type="rectangle" id="patch-b">
        <transform name="to_world">
            <scale x="0.6" y="0.6"/>
            <translate x="0.7"/>
        </transform>
        <bsdf type="diffuse">
            <spectrum name="reflectance" value="360:0.5, 365:0.5, 370:0.5, 375:0.5, 380:0.5, 385:0.5, 390:0.5, 395:0.5, 400:0.500002, 405:0.500006, 410:0.500022, 415:0.500073, 420:0.500222, 425:0.500557, 430:0.499922, 435:0.484265, 440:0.396866, 445:0.200895, 450:0.086389, 455:0.24691, 460:0.494944, 465:0.643975, 470:0.729846, 475:0.802981, 480:0.86679, 485:0.910247, 490:0.923393, 495:0.902026, 500:0.849239, 505:0.774376, 510:0.690022, 515:0.608402, 520:0.538544, 525:0.484947, 530:0.447697, 535:0.423592, 540:0.407753, 545:0.395358, 550:0.383139, 555:0.370287, 560:0.358449, 565:0.350776, 570:0.350388, 575:0.358908, 580:0.375707, 585:0.3982, 590:0.424227, 595:0.465094, 600:0.576474, 605:0.796362, 610:0.937877, 615:0.811701, 620:0.609186, 625:0.518427, 630:0.501186, 635:0.499865, 640:0.499927, 645:0.499976, 650:0.499993, 655:0.499998, 660:0.499999, 665:0.5, 670:0.5, 675:0.5, 680:0.5, 685:0.5, 690:0.5, 695:0.5, 700:0.5, 705:0.5, 710:0.5, 715:0.5, 720:0.5, 725:0.5, 730:0.5, 735:0.5, 740:0.5, 745:0.5, 750:0.5, 755:0.5, 760:0.5, 765:0.5, 770:0.5, 775:0.5, 780:0.5, 785:0.5, 790:0.5, 795:0.5, 800:0.5, 805:0.5, 810:0.5, 815:0.5, 820:0.5, 825:0.5, 830:0.5"/>
        </bsdf>
    </shape>
</scene>
