<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's cylinder (issue 19): an open cylinder with a two-sided
     checkerboard diffuse BSDF (its uv: u around, v along the axis), tilted
     so that its inside shows, standing on a grey floor and lit by a
     rectangle area light, beside a thin emitting cylinder lying on the floor
     (an area emitter, sampled by area, emitting outward). Compared with Mitsuba 3.9.1 in
     tests/reference.rs (cylinder_matches_mitsuba). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0.5, -6, 3.6" target="0, 0, 0.6" up="0, 0, 1"/>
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

    <texture type="checkerboard" id="checks">
        <rgb name="color0" value="0.8, 0.55, 0.2"/>
        <rgb name="color1" value="0.15, 0.35, 0.7"/>
        <transform name="to_uv">
            <scale x="8" y="3"/>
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

    <!-- Light: 3 x 3 at height 5, facing down, tilted toward the camera. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="1.5"/>
            <rotate x="1" angle="160"/>
            <translate x="-1" y="1" z="5"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="4, 4, 4"/>
        </emitter>
    </shape>

    <!-- The open cylinder: p0, p1 and radius in object space, tilted toward
         the camera and turned by to_world. -->
    <shape type="cylinder">
        <point name="p0" x="0" y="0" z="0"/>
        <point name="p1" x="0" y="-0.9" z="1.4"/>
        <float name="radius" value="0.7"/>
        <transform name="to_world">
            <rotate z="1" angle="20"/>
            <translate x="-0.6" y="0.6" z="0.1"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <ref name="reflectance" id="checks"/>
            </bsdf>
        </bsdf>
    </shape>

    <!-- The emitting cylinder: radius 0.15, length 2, along x on the floor. -->
    <shape type="cylinder">
        <point name="p0" x="-1" y="0" z="0"/>
        <point name="p1" x="1" y="0" z="0"/>
        <float name="radius" value="0.15"/>
        <transform name="to_world">
            <rotate z="1" angle="-25"/>
            <translate x="1.1" y="-1.4" z="0.16"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="6, 3, 1"/>
        </emitter>
    </shape>
</scene>
