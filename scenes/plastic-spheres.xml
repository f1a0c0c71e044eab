<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's plastic and roughplastic (issue 16) on four spheres over a
     diffuse floor, lit by a rectangle area light and a dim constant
     environment (so the coatings reflect something everywhere). Left to
     right: smooth plastic, red, linear; smooth plastic with a checkerboard
     diffuse_reflectance, nonlinear, int_ior 1.9; roughplastic Beckmann
     alpha 0.1, blue; roughplastic GGX alpha 0.3, checkerboard, nonlinear,
     specular_reflectance 0.8. Compared with Mitsuba 3.9.1 in
     tests/reference.rs (plastic_spheres_match_mitsuba). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="48"/>
        <transform name="to_world">
            <lookat origin="0, -6.5, 3.2" target="0, 0, 0.3" up="0, 0, 1"/>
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

    <emitter type="constant">
        <rgb name="radiance" value="0.15, 0.15, 0.15"/>
    </emitter>

    <texture type="checkerboard" id="checks">
        <rgb name="color0" value="0.85, 0.6, 0.2"/>
        <rgb name="color1" value="0.1, 0.3, 0.7"/>
        <transform name="to_uv">
            <scale x="8" y="4"/>
        </transform>
    </texture>

    <!-- Floor: 8 x 8, grey. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
    </shape>

    <!-- Light: 4 x 4 at height 4, facing down, tilted toward the camera
         (large, so that the floor's caustics through the smooth coatings,
         found only by BSDF sampling, are not too heavy-tailed). -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="2"/>
            <rotate x="1" angle="160"/>
            <translate y="-1" z="4"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="2, 2, 2"/>
        </emitter>
    </shape>

    <shape type="sphere">
        <point name="center" x="-2.1" y="0" z="0.6"/>
        <float name="radius" value="0.6"/>
        <bsdf type="plastic">
            <rgb name="diffuse_reflectance" value="0.7, 0.1, 0.1"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="-0.7" y="0" z="0.6"/>
        <float name="radius" value="0.6"/>
        <bsdf type="plastic">
            <ref name="diffuse_reflectance" id="checks"/>
            <boolean name="nonlinear" value="true"/>
            <float name="int_ior" value="1.9"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="0.7" y="0" z="0.6"/>
        <float name="radius" value="0.6"/>
        <bsdf type="roughplastic">
            <rgb name="diffuse_reflectance" value="0.1, 0.2, 0.6"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="2.1" y="0" z="0.6"/>
        <float name="radius" value="0.6"/>
        <bsdf type="roughplastic">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.3"/>
            <ref name="diffuse_reflectance" id="checks"/>
            <rgb name="specular_reflectance" value="0.8, 0.8, 0.8"/>
            <boolean name="nonlinear" value="true"/>
        </bsdf>
    </shape>
</scene>
