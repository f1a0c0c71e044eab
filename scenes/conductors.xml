<?xml version="1.0" encoding="utf-8"?>
<!-- Metals under a rectangular area light and a dim constant environment,
     on a grey diffuse floor. Back row: a smooth gold mirror (conductor,
     Au), rough copper (roughconductor, Beckmann, alpha 0.1), rough aluminium
     (GGX, alpha 0.3, all-normals sampling). Front row: a rough perfect
     mirror (material none, GGX) with a checkerboard alpha texture
     (0.05 / 0.4) and a tinted specular_reflectance, and rough chromium
     (Beckmann, alpha 0.02, near the mirror limit). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 3.2, 7.5" target="0, 0.55, 0" up="0, 1, 0"/>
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

    <emitter type="constant">
        <rgb name="radiance" value="0.25, 0.3, 0.4"/>
    </emitter>

    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1.2" y="0.8"/>
            <rotate x="1" angle="90"/>
            <translate x="-0.8" y="4" z="0.8"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="9, 8.5, 8"/>
        </emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="6"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.45, 0.45, 0.45"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="-2.2" y="0.8" z="-1"/>
        <float name="radius" value="0.8"/>
        <bsdf type="conductor">
            <string name="material" value="Au"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="0" y="0.8" z="-1"/>
        <float name="radius" value="0.8"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="2.2" y="0.8" z="-1"/>
        <float name="radius" value="0.8"/>
        <bsdf type="roughconductor">
            <string name="material" value="Al"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.3"/>
            <boolean name="sample_visible" value="false"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.7"/>
            <rotate x="1" angle="60"/>
            <translate x="-1.1" y="0.7" z="1.2"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="distribution" value="ggx"/>
            <texture type="checkerboard" name="alpha">
                <float name="color0" value="0.05"/>
                <float name="color1" value="0.4"/>
                <transform name="to_uv">
                    <scale x="6" y="3"/>
                </transform>
            </texture>
            <rgb name="specular_reflectance" value="0.9, 0.75, 0.6"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="1.1" y="0.7" z="1.2"/>
        <float name="radius" value="0.7"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cr"/>
            <float name="alpha" value="0.02"/>
        </bsdf>
    </shape>
</scene>
