<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's normalmap and bumpmap with floor_tiles_normalmap.jpg and
     floor_tiles_bumpmap.png (Mitsuba's documentation textures): left, a
     normal-mapped diffuse sphere; middle, a bump-mapped (scale 0.02) rough
     plastic sphere, rotated; right, a normal-mapped anisotropic rough
     conductor on a tilted rectangle (a mesh with uvs). Lit by a rectangular
     area light and a dim constant environment; full global illumination.
     Textures come from ../shared/mitsuba-gallery/common/textures (beside
     the checkout). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="textures" value="../../shared/mitsuba-gallery/common/textures"/>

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
        <point name="center" x="-1.9" y="0.8" z="0"/>
        <float name="radius" value="0.8"/>
        <bsdf type="normalmap">
            <texture name="normalmap" type="bitmap">
                <boolean name="raw" value="true"/>
                <string name="filename" value="$textures/floor_tiles_normalmap.jpg"/>
            </texture>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.7, 0.6, 0.5"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="sphere">
        <transform name="to_world">
            <rotate x="1" angle="-60"/>
            <scale value="0.8"/>
            <translate y="0.8"/>
        </transform>
        <bsdf type="bumpmap">
            <float name="scale" value="0.02"/>
            <texture name="height" type="bitmap">
                <boolean name="raw" value="true"/>
                <string name="filename" value="$textures/floor_tiles_bumpmap.png"/>
            </texture>
            <bsdf type="roughplastic">
                <rgb name="diffuse_reflectance" value="0.2, 0.4, 0.7"/>
                <float name="alpha" value="0.2"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.8"/>
            <rotate y="1" angle="-35"/>
            <rotate x="1" angle="-20"/>
            <translate x="1.9" y="0.85" z="0"/>
        </transform>
        <bsdf type="normalmap">
            <texture name="normalmap" type="bitmap">
                <boolean name="raw" value="true"/>
                <string name="filename" value="$textures/floor_tiles_normalmap.jpg"/>
            </texture>
            <bsdf type="roughconductor">
                <string name="material" value="Al"/>
                <string name="distribution" value="ggx"/>
                <float name="alpha_u" value="0.3"/>
                <float name="alpha_v" value="0.05"/>
            </bsdf>
        </bsdf>
    </shape>
</scene>
