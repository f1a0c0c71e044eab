<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's mesh_attribute texture (issue 16): one bumpy grid
     (meshes/attribute-grid.ply: colours per vertex as red/green/blue, per
     face as color_0..2, a weight per face as weight_0) shown three times:
     diffuse with its vertex_color (interpolated), diffuse with its face_color
     at scale 0.8 (flat per triangle), and a roughconductor whose roughness
     is its face_weight (a float attribute). A directional light and a dim
     constant sky, path tracing with max_depth 3. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, -6.5, 5" target="0, 0, 0" up="0, 0, 1"/>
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
        <rgb name="radiance" value="0.2"/>
    </emitter>
    <emitter type="directional">
        <vector name="direction" x="0.4" y="0.6" z="-1"/>
        <rgb name="irradiance" value="2.5"/>
    </emitter>

    <texture type="mesh_attribute" id="vertex-colors">
        <string name="name" value="vertex_color"/>
    </texture>

    <shape type="ply">
        <string name="filename" value="meshes/attribute-grid.ply"/>
        <transform name="to_world">
            <translate x="-2.2" y="0.6"/>
        </transform>
        <bsdf type="diffuse">
            <ref name="reflectance" id="vertex-colors"/>
        </bsdf>
    </shape>

    <shape type="ply">
        <string name="filename" value="meshes/attribute-grid.ply"/>
        <transform name="to_world">
            <translate x="0" y="-0.6"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="mesh_attribute" name="reflectance">
                <string name="name" value="face_color"/>
                <float name="scale" value="0.8"/>
            </texture>
        </bsdf>
    </shape>

    <shape type="ply">
        <string name="filename" value="meshes/attribute-grid.ply"/>
        <transform name="to_world">
            <translate x="2.2" y="0.6"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <string name="distribution" value="ggx"/>
            <texture type="mesh_attribute" name="alpha">
                <string name="name" value="face_weight"/>
            </texture>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="6"/>
            <translate z="-0.3"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.35"/>
        </bsdf>
    </shape>
</scene>
