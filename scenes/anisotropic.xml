<?xml version="1.0" encoding="utf-8"?>
<!-- Anisotropic roughness (alpha_u ≠ alpha_v), oriented by Mitsuba's shading
     frame (s along dp/du): a rotated analytic sphere (Beckmann, Al), a mesh
     rectangle with uvs (GGX, Au) and a tilted disk (GGX, Cu), beside an
     isotropic rough conductor that must not see the frame. Lit by a
     spherical area light and a dim constant environment on a diffuse
     floor. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 2.4, 6.5" target="0, 0.7, 0" up="0, 1, 0"/>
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
        <rgb name="radiance" value="0.2, 0.25, 0.3"/>
    </emitter>

    <!-- A spherical light: both renderers sample it uniformly in its cone. -->
    <shape type="sphere">
        <point name="center" x="-0.5" y="4" z="1.5"/>
        <float name="radius" value="0.4"/>
        <emitter type="area">
            <rgb name="radiance" value="50, 47, 44"/>
        </emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="6"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.4, 0.4, 0.4"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <transform name="to_world">
            <rotate z="1" angle="30"/>
            <rotate x="1" angle="-50"/>
            <scale value="0.8"/>
            <translate x="-1.9" y="0.8"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Al"/>
            <string name="distribution" value="beckmann"/>
            <float name="alpha_u" value="0.08"/>
            <float name="alpha_v" value="0.4"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="0" y="0.5" z="1.2"/>
        <float name="radius" value="0.5"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cr"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.7"/>
            <rotate y="1" angle="25"/>
            <rotate x="1" angle="-25"/>
            <translate x="0" y="0.9" z="-0.6"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha_u" value="0.4"/>
            <float name="alpha_v" value="0.08"/>
        </bsdf>
    </shape>

    <shape type="disk">
        <transform name="to_world">
            <scale value="0.8"/>
            <rotate y="1" angle="-30"/>
            <rotate x="1" angle="-30"/>
            <translate x="1.9" y="0.9" z="0"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha_u" value="0.08"/>
            <float name="alpha_v" value="0.4"/>
        </bsdf>
    </shape>
</scene>
