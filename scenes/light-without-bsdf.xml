<?xml version="1.0" encoding="utf-8"?>
<!-- A rectangle area light with no <bsdf> over a diffuse floor (issue 23).
     Mitsuba gives a shape that carries an emitter and no BSDF a *black*
     diffuse BSDF (src/render/shape.cpp: reflectance 0), and every other
     shape without a BSDF a diffuse one of reflectance 0.5. With the 0.5
     default on the light, the floor's light that reaches the light's own
     surface is reflected back, and the floor reads brighter than Mitsuba's
     (tests/reference.rs: light_without_bsdf_is_black_as_in_mitsuba). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <!-- Just under the light, looking straight down: only the floor in view
             (a black pixel would have no noise and a block z of 0). -->
        <float name="fov" value="90"/>
        <transform name="to_world">
            <lookat origin="0, 0, 0.45" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="160"/>
            <integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- The floor: 4 x 4, albedo 0.8. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="2"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8, 0.8, 0.8"/>
        </bsdf>
    </shape>

    <!-- The light: 1.6 x 1.6 at height 0.5, facing down, no BSDF. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.8"/>
            <rotate x="1" angle="180"/>
            <translate z="0.5"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="4, 4, 4"/>
        </emitter>
    </shape>
</scene>
