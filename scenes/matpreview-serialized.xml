<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's material-preview geometry read from its .serialized file (the
     gallery's common/meshes/matpreview.serialized, format version 3, three
     meshes: 0 the backdrop, 1 the inner stand, 2 the object), placed as the
     gallery's include/matpreview.xml places them, plus a shapegroup (the
     stand, small, and a sphere) instanced twice. Diffuse BSDFs only, a
     uniform environment and a spherical light, box filter. The meshes come
     from ../shared beside the checkout (-D meshes=DIR elsewhere). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="meshes" value="../../shared/mitsuba-gallery/common/meshes"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective">
        <string name="fov_axis" value="smaller"/>
        <float name="fov" value="28.8415"/>
        <transform name="to_world">
            <lookat target="3.04072, -2.85176, 2.80939" origin="3.69558, -3.46243, 3.25463" up="-0.317366, 0.312466, 0.895346"/>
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
        <rgb name="radiance" value="0.6"/>
    </emitter>

    <shape type="sphere">
        <point name="center" x="2.5" y="0.5" z="4"/>
        <float name="radius" value="0.6"/>
        <emitter type="area">
            <rgb name="radiance" value="12"/>
        </emitter>
    </shape>

    <bsdf type="diffuse" id="object">
        <rgb name="reflectance" value="0.2, 0.25, 0.7"/>
    </bsdf>
    <bsdf type="diffuse" id="stand">
        <rgb name="reflectance" value="0.18"/>
    </bsdf>
    <bsdf type="diffuse" id="backdrop">
        <rgb name="reflectance" value="0.5, 0.45, 0.35"/>
    </bsdf>
    <bsdf type="diffuse" id="pebble">
        <rgb name="reflectance" value="0.7, 0.3, 0.2"/>
    </bsdf>

    <shape type="serialized">
        <string name="filename" value="$meshes/matpreview.serialized"/>
        <integer name="shape_index" value="2"/>
        <transform name="to_world">
            <matrix value="0.614046 0.614047 0 -1.78814e-07 -0.614047 0.614046 0 2.08616e-07 0 0 0.868393 1.02569 0 0 0 1"/>
            <translate z="0.01"/>
        </transform>
        <ref id="object"/>
    </shape>

    <shape type="serialized">
        <string name="filename" value="$meshes/matpreview.serialized"/>
        <integer name="shape_index" value="1"/>
        <transform name="to_world">
            <matrix value="1 0 0 0 0 1 0 0 0 0 1 0.0252155 0 0 0 1"/>
        </transform>
        <ref id="stand"/>
    </shape>

    <shape type="serialized">
        <string name="filename" value="$meshes/matpreview.serialized"/>
        <integer name="shape_index" value="0"/>
        <transform name="to_world">
            <rotate z="1" angle="-4.3"/>
            <matrix value="3.38818 -4.06354 0 -1.74958 4.06354 3.38818 0 1.43683 0 0 5.29076 -0.0120714 0 0 0 1"/>
        </transform>
        <ref id="backdrop"/>
    </shape>

    <!-- A small stand with a ball on it, placed twice. -->
    <shape type="shapegroup" id="pebble_group">
        <shape type="serialized">
            <string name="filename" value="$meshes/matpreview.serialized"/>
            <integer name="shape_index" value="1"/>
            <transform name="to_world">
                <scale value="0.25"/>
            </transform>
            <ref id="stand"/>
        </shape>
        <shape type="sphere">
            <point name="center" x="0" y="0" z="0.55"/>
            <float name="radius" value="0.15"/>
            <ref id="pebble"/>
        </shape>
    </shape>

    <shape type="instance">
        <ref id="pebble_group"/>
        <transform name="to_world">
            <translate x="1.2" y="1.0" z="0.0"/>
        </transform>
    </shape>
    <shape type="instance">
        <ref id="pebble_group"/>
        <transform name="to_world">
            <rotate z="1" angle="30"/>
            <scale value="1.3"/>
            <translate x="-1.0" y="-1.4" z="0.0"/>
        </transform>
    </shape>
</scene>
