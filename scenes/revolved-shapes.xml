<?xml version="1.0" encoding="utf-8"?>
<!-- The analytic surfaces of revolution of issue 19, rendered exactly (no
     tessellation) by the path tracer: a checkered torus (uv: φ around the
     axis, θ around the tube), a glowing thin torus ring (r/R = 0.02, an area
     emitter sampled by area), pbrt-v3's cone, paraboloid (cut open by
     phimax) and hyperboloid, on a grey floor under a rectangle light. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, -9, 5" target="0, 0, 0.7" up="0, 0, 1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="160"/>
            <integer name="height" value="96"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <texture type="checkerboard" id="checks">
        <rgb name="color0" value="0.8, 0.55, 0.2"/>
        <rgb name="color1" value="0.15, 0.35, 0.7"/>
        <transform name="to_uv">
            <scale x="16" y="6"/>
        </transform>
    </texture>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="8"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="1.5"/>
            <rotate x="1" angle="160"/>
            <translate x="-1" y="1" z="6"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="5, 5, 5"/>
        </emitter>
    </shape>

    <!-- The torus, R = 1, r = 0.4, tilted, standing on the floor. -->
    <shape type="torus">
        <float name="major_radius" value="1"/>
        <float name="minor_radius" value="0.4"/>
        <transform name="to_world">
            <rotate x="1" angle="60"/>
            <translate x="-0.3" y="0.5" z="1.28"/>
        </transform>
        <bsdf type="diffuse">
            <ref name="reflectance" id="checks"/>
        </bsdf>
    </shape>

    <!-- A thin emitting ring around the scene, r/R = 0.02. -->
    <shape type="torus">
        <float name="major_radius" value="1"/>
        <float name="minor_radius" value="0.02"/>
        <transform name="to_world">
            <scale value="0.6"/>
            <translate x="-0.3" y="-1.6" z="0.03"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="8, 3, 1"/>
        </emitter>
    </shape>

    <shape type="cone">
        <float name="radius" value="0.6"/>
        <float name="height" value="1.4"/>
        <transform name="to_world">
            <translate x="-2.8" y="0.3" z="0"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.2, 0.2"/>
        </bsdf>
    </shape>

    <shape type="paraboloid">
        <float name="radius" value="0.7"/>
        <float name="zmin" value="0"/>
        <float name="zmax" value="1.2"/>
        <float name="phimax" value="270"/>
        <transform name="to_world">
            <rotate z="1" angle="200"/>
            <translate x="2.4" y="0.9" z="0"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.2, 0.6, 0.3"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="hyperboloid">
        <point name="p1" x="0.6" y="-0.4" z="0"/>
        <point name="p2" x="-0.2" y="0.6" z="1.2"/>
        <transform name="to_world">
            <rotate z="1" angle="30"/>
            <translate x="1.6" y="-2.4" z="0"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.75, 0.75, 0.75"/>
            </bsdf>
        </bsdf>
    </shape>
</scene>
