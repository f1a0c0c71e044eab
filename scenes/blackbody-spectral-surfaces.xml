<?xml version="1.0" encoding="utf-8"?>
<!-- A blackbody-lit scene (issue 20): two small spherical lights with
     Mitsuba's `blackbody` radiance (Planck's law in W m^-2 sr^-1 nm^-1, the
     scene in metres), a warm one at 2700 K and a hot one at 9000 K, over a
     grey floor and a white, a red and a blue diffuse sphere (sRGB
     reflectances, upsampled in spectral variants), a dark grey back wall.
     path, max_depth 4, box filter, 96x72. 
     This copy (blackbody-spectral-surfaces.xml) gives every reflectance as
     a <spectrum>: uniform 0.5, 0.2 and 0.8 for the greys, and for the red
     and blue spheres Mitsuba 3.9.1's sRGB upsampling of (0.75, 0.12, 0.08)
     and (0.1, 0.25, 0.7) (mi.srgb_model_eval) tabulated every 10 nm, so both
     renderers see the same reflectance spectra and no upsampling table. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="4"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, -4.2, 1.6" target="0, 0, 0.45" up="0, 0, 1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="72"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="sphere">
        <point name="center" x="-1.3" y="-0.4" z="1.7"/>
        <float name="radius" value="0.035"/>
        <emitter type="area">
            <spectrum type="blackbody" name="radiance">
                <float name="temperature" value="2700"/>
            </spectrum>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.4" y="-0.2" z="1.9"/>
        <float name="radius" value="0.006"/>
        <emitter type="area">
            <spectrum type="blackbody" name="radiance">
                <float name="temperature" value="9000"/>
            </spectrum>
        </emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
        </transform>
        <bsdf type="diffuse">
            <spectrum name="reflectance" value="0.5"/>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
            <rotate x="1" angle="90"/>
            <translate y="1.5"/>
        </transform>
        <bsdf type="diffuse">
            <spectrum name="reflectance" value="0.2"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="0" y="0.2" z="0.5"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <spectrum name="reflectance" value="0.8"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-1.05" y="-0.2" z="0.35"/>
        <float name="radius" value="0.35"/>
        <bsdf type="diffuse">
            <spectrum name="reflectance"
                  value="360:0.5187, 370:0.3988, 380:0.3025, 390:0.2327, 400:0.1843, 410:0.1510, 420:0.1278, 430:0.1116, 440:0.1002, 450:0.0923, 460:0.0870, 470:0.0839, 480:0.0827, 490:0.0832, 500:0.0856, 510:0.0899, 520:0.0967, 530:0.1066, 540:0.1207, 550:0.1408, 560:0.1696, 570:0.2114, 580:0.2719, 590:0.3573, 600:0.4691, 610:0.5956, 620:0.7136, 630:0.8053, 640:0.8685, 650:0.9098, 660:0.9366, 670:0.9542, 680:0.9661, 690:0.9743, 700:0.9802, 710:0.9844, 720:0.9875, 730:0.9899, 740:0.9917, 750:0.9932, 760:0.9943, 770:0.9952, 780:0.9959, 790:0.9965, 800:0.9970, 810:0.9974, 820:0.9977, 830:0.9980"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.05" y="-0.3" z="0.35"/>
        <float name="radius" value="0.35"/>
        <bsdf type="diffuse">
            <spectrum name="reflectance"
                  value="360:0.9311, 370:0.9189, 380:0.9040, 390:0.8859, 400:0.8639, 410:0.8373, 420:0.8054, 430:0.7677, 440:0.7242, 450:0.6753, 460:0.6222, 470:0.5668, 480:0.5113, 490:0.4579, 500:0.4083, 510:0.3636, 520:0.3242, 530:0.2902, 540:0.2610, 550:0.2362, 560:0.2152, 570:0.1976, 580:0.1827, 590:0.1701, 600:0.1596, 610:0.1508, 620:0.1434, 630:0.1373, 640:0.1323, 650:0.1283, 660:0.1252, 670:0.1228, 680:0.1213, 690:0.1204, 700:0.1203, 710:0.1208, 720:0.1221, 730:0.1241, 740:0.1268, 750:0.1305, 760:0.1350, 770:0.1406, 780:0.1474, 790:0.1556, 800:0.1654, 810:0.1770, 820:0.1909, 830:0.2073"/>
        </bsdf>
    </shape>
</scene>
