<?xml version="1.0" encoding="utf-8"?>
<!-- Sharp edges for the reconstruction filters: a checkerboard quad seen at an
     angle (edges at every orientation, squares a few pixels wide) and a
     checkered sphere whose silhouette meets the black background, under a
     directional light, direct lighting only. Every pixel is an average of
     noise-free radiance over the filter's footprint, so the image shows the
     filter itself. 64×64; `-D filter=tent` etc. picks the filter (default
     gaussian, Mitsuba's default). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="filter" value="gaussian"/>

    <integrator type="path">
        <integer name="max_depth" value="2"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0.6, -3.2, 3.4" target="0, 0, 0" up="0, 0, 1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/>
            <integer name="height" value="64"/>
            <rfilter type="$filter"/>
        </film>
    </sensor>

    <emitter type="directional">
        <vector name="direction" x="0.3" y="0.5" z="-1"/>
        <rgb name="irradiance" value="3, 3, 3"/>
    </emitter>

    <shape type="rectangle">
        <transform name="to_world">
            <rotate z="1" angle="20"/>
            <scale value="1.6"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.9, 0.8, 0.6"/>
                <rgb name="color1" value="0.05, 0.1, 0.3"/>
                <transform name="to_uv">
                    <scale x="6" y="6"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.5"/>
            <rotate x="1" angle="70"/>
            <translate x="0.6" y="0.4" z="0.9"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.3, 0.1"/>
                <rgb name="color1" value="0.1, 0.7, 0.2"/>
                <transform name="to_uv">
                    <scale x="8" y="4"/>
                </transform>
            </texture>
        </bsdf>
    </shape>
</scene>
