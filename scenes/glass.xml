<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's dielectrics over a checkerboard floor, under a square area
     light and a dim uniform sky: a smooth glass sphere (bk7 in air, the
     defaults), a rough glass sphere (GGX, alpha 0.2, water) and a thin pane
     standing behind them (thindielectric, tinted). Refraction, total internal
     reflection, caustics on the floor, the pane's straight-through view. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="10"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, -6, 2.6" target="0, 0, 0.6" up="0, 0, 1"/>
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
        <rgb name="radiance" value="0.15, 0.17, 0.2"/>
    </emitter>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="1.2"/>
            <rotate x="1" angle="180"/>
            <translate x="0.5" y="0.5" z="4"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="6, 6, 6"/>
        </emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.8, 0.75"/>
                <rgb name="color1" value="0.15, 0.2, 0.35"/>
                <transform name="to_uv">
                    <scale x="8" y="8"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="-0.9" y="-0.2" z="0.7"/>
        <float name="radius" value="0.7"/>
        <bsdf type="dielectric"/>
    </shape>

    <shape type="sphere">
        <point name="center" x="0.9" y="-0.4" z="0.6"/>
        <float name="radius" value="0.6"/>
        <bsdf type="roughdielectric">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.2"/>
            <string name="int_ior" value="water"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1.6" y="0.9"/>
            <rotate x="1" angle="90"/>
            <translate x="0.2" y="1.3" z="0.9"/>
        </transform>
        <bsdf type="thindielectric">
            <rgb name="specular_transmittance" value="0.7, 0.9, 0.8"/>
        </bsdf>
    </shape>
</scene>
