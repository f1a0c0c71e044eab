"""compare/gallery.py's pieces that need neither renderer: the blocker names
taken from penumbra's errors and the batch block z-test."""
import numpy as np

from compare import gallery


def test_blockers_name_the_feature():
    assert gallery.blocker_of('error: a.xml:3:5: <bsdf type="roughplastic">: unsupported BSDF type; '
                              'supported: diffuse') == 'bsdf type="roughplastic"'
    assert gallery.blocker_of("error: a.xml:5:5: unsupported object <sampler type=\"ldsampler\"> in <scene>; "
                              "supported: <integrator>") == '<sampler type="ldsampler"> (top level)'
    assert gallery.blocker_of("error: m.xml:22:3: <sensor type=\"perspective\">: unknown parameter "
                              "'focus_distance' (<float>); supported parameters: to_world") == \
        "perspective: parameter focus_distance"


def test_batch_ztest_accepts_the_same_estimator_and_rejects_a_shift():
    # Fixed seed; 16 batches of a 32x32 noisy constant image per side. Same
    # mean: max |z| over 48 block-channels stays below the critical value
    # (false failure ~1-2% for 15-dof variances; this seed passes). A 5%
    # shift is ~20 standard errors: it fails.
    rng = np.random.default_rng(7)
    a = [1.0 + 0.1 * rng.standard_normal((32, 32, 3)) for _ in range(16)]
    b = [1.0 + 0.1 * rng.standard_normal((32, 32, 3)) for _ in range(16)]
    zmax, zc, m = gallery.agreement(gallery.batch_stats(a), gallery.batch_stats(b), 16, 16)
    assert m == 48 and zmax < zc
    shifted = [x * 1.05 for x in b]
    zmax, zc, _ = gallery.agreement(gallery.batch_stats(a), gallery.batch_stats(shifted), 16, 16)
    assert zmax > zc
