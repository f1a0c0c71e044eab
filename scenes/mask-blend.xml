<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's mask, blendbsdf and null: a leaf cut out of a rectangle by
     leaf_mask.png (Mitsuba's documentation texture) in front of a sphere
     whose BSDF blends a red and a white diffuse with a
     checkerboard weight, over a floor with a half-opaque mask, and a null
     rectangle that must stay invisible. Lit by a rectangular area light and
     a dim constant environment; full global illumination. Textures come from
     ../shared/mitsuba-gallery/common/textures (beside the checkout). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="textures" value="../../shared/mitsuba-gallery/common/textures"/>

    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, -5, 2.2" target="0, 0, 0.6" up="0, 0, 1"/>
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
        <rgb name="radiance" value="0.15"/>
    </emitter>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="1.2"/>
            <rotate x="1" angle="180"/>
            <translate x="1" y="-1" z="4"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="6"/>
        </emitter>
    </shape>

    <!-- floor: a diffuse checkerboard seen through nothing -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
        </transform>
        <bsdf type="diffuse">
            <texture name="reflectance" type="checkerboard">
                <rgb name="color0" value="0.7"/>
                <rgb name="color1" value="0.25"/>
                <transform name="to_uv"><scale x="6" y="6"/></transform>
            </texture>
        </bsdf>
    </shape>

    <!-- a sphere of blended diffuse reflectances -->
    <shape type="sphere">
        <float name="radius" value="0.7"/>
        <point name="center" x="0.5" y="0.6" z="0.7"/>
        <bsdf type="blendbsdf">
            <texture name="weight" type="checkerboard">
                <rgb name="color0" value="0.9"/>
                <rgb name="color1" value="0.15"/>
                <transform name="to_uv"><scale x="8" y="4"/></transform>
            </texture>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.8, 0.15, 0.1"/>
            </bsdf>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.85, 0.85, 0.8"/>
            </bsdf>
        </bsdf>
    </shape>

    <!-- the leaf: a mask cut out by a texture, two-sided green diffuse inside -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.8"/>
            <rotate x="1" angle="80"/>
            <translate x="-0.7" y="-0.6" z="0.85"/>
        </transform>
        <bsdf type="mask">
            <texture name="opacity" type="bitmap">
                <string name="filename" value="$textures/leaf_mask.png"/>
            </texture>
            <bsdf type="twosided">
                <bsdf type="diffuse">
                    <rgb name="reflectance" value="0.2, 0.6, 0.15"/>
                </bsdf>
            </bsdf>
        </bsdf>
    </shape>

    <!-- a pane of constant opacity 0.4 and an invisible null one -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.5" y="0.6"/>
            <rotate x="1" angle="90"/>
            <translate x="1.6" y="-1.2" z="0.6"/>
        </transform>
        <bsdf type="mask">
            <float name="opacity" value="0.4"/>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.1, 0.2, 0.7"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.8" y="0.8"/>
            <rotate x="1" angle="90"/>
            <translate x="-0.1" y="-1.8" z="0.8"/>
        </transform>
        <bsdf type="null"/>
    </shape>
</scene>
