<?xml version="1.0" encoding="utf-8"?>
<!-- Textured emitters (issue 16) over a grey diffuse floor: a tilted
     rectangle area light whose radiance is a checkerboard (seen by the
     camera, and sampled by solid angle), a sphere light whose radiance is
     a scene-level checkerboard given by <ref> (sampled by its visible cone),
     and a spot light projecting a checkerboard (Mitsuba's direction_to_uv)
     onto the floor, beside a diffuse box. Mitsuba's checkerboard takes
     colours in [0, 1] only (its sRGB reflectance check), hence the dim
     lights. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 3.5, 6" target="0, 0.6, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/>
            <integer name="height" value="96"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <texture type="checkerboard" id="sphere_checks">
        <rgb name="color0" value="1, 0.9, 0.3"/>
        <rgb name="color1" value="0.1, 0.3, 1"/>
        <transform name="to_uv">
            <scale x="6" y="3"/>
        </transform>
    </texture>

    <!-- Faces the floor and the camera: normal (0, -0.5, 0.87). -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1.5" y="0.9"/>
            <rotate x="1" angle="30"/>
            <translate x="-1.2" y="2.2" z="-1.5"/>
        </transform>
        <emitter type="area">
            <texture type="checkerboard" name="radiance">
                <rgb name="color0" value="1, 0.4, 0.1"/>
                <rgb name="color1" value="0.1, 0.4, 1"/>
                <transform name="to_uv">
                    <scale x="3" y="2"/>
                </transform>
            </texture>
        </emitter>
    </shape>

    <shape type="sphere">
        <point name="center" x="1.6" y="1.4" z="-0.8"/>
        <float name="radius" value="0.6"/>
        <emitter type="area">
            <ref name="radiance" id="sphere_checks"/>
        </emitter>
    </shape>

    <emitter type="spot">
        <rgb name="intensity" value="25"/>
        <float name="cutoff_angle" value="25"/>
        <float name="beam_width" value="18"/>
        <texture type="checkerboard" name="texture">
            <rgb name="color0" value="1, 0.9, 0.8"/>
            <rgb name="color1" value="0.1, 0.2, 0.1"/>
            <transform name="to_uv">
                <scale value="4"/>
            </transform>
        </texture>
        <transform name="to_world">
            <lookat origin="0.5, 3.5, 1.5" target="0.3, 0, 0.8" up="1, 0, 0"/>
        </transform>
    </emitter>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="5"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
    </shape>

    <shape type="cube">
        <transform name="to_world">
            <scale value="0.35"/>
            <rotate y="1" angle="30"/>
            <translate x="-0.3" y="0.35" z="0.3"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.6, 0.5"/>
        </bsdf>
    </shape>
</scene>
