<?xml version="1.0" encoding="utf-8"?>
<!-- revolved-analytic.xml with each analytic shape replaced by a fine mesh
     of the same surface (scenes/meshes/revolved-*.ply, written by
     reference/tessellate_revolved.py: vertices on the surface, analytic
     vertex normals and uv; chord error below 3e-4 of the shapes' size, under
     1% of a pixel here). Rendered by Mitsuba 3.9.1 for
     reference/revolved-tessellated.exr. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="34"/>
        <transform name="to_world">
            <lookat origin="0, -9, 5" target="0, 0, 0.6" up="0, 0, 1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="64"/>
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

    <!-- The torus, R = 1, r = 0.4, tilted, standing on the floor; one-sided checkerboard (uv). -->
    <shape type="ply">
        <string name="filename" value="meshes/revolved-torus.ply"/>
        <transform name="to_world">
            <rotate x="1" angle="60"/>
            <translate x="-0.3" y="0.5" z="1.28"/>
        </transform>
        <bsdf type="diffuse">
            <ref name="reflectance" id="checks"/>
        </bsdf>
    </shape>

    <!-- A thin emitting ring, r/R = 0.03 (area emitter, sampled by area). -->
    <shape type="ply">
        <string name="filename" value="meshes/revolved-ring.ply"/>
        <transform name="to_world">
            <scale value="0.6"/>
            <translate x="-0.3" y="-1.6" z="0.04"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="8, 3, 1"/>
        </emitter>
    </shape>

    <!-- pbrt-v3's cone, one-sided (its outside is the front). -->
    <shape type="ply">
        <string name="filename" value="meshes/revolved-cone.ply"/>
        <transform name="to_world">
            <translate x="-2.5" y="0.3" z="0"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.2, 0.2"/>
        </bsdf>
    </shape>

    <!-- The paraboloid cut open by phimax, flip_normals, one-sided: its inside is the front, its outside black (the mesh's normals and winding are flipped by the generator). -->
    <shape type="ply">
        <string name="filename" value="meshes/revolved-paraboloid.ply"/>
        <transform name="to_world">
            <rotate z="1" angle="200"/>
            <translate x="2.3" y="0.9" z="0"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.6, 0.3"/>
        </bsdf>
    </shape>

    <!-- The hyperboloid swept by p1 -> p2, two-sided. -->
    <shape type="ply">
        <string name="filename" value="meshes/revolved-hyperboloid.ply"/>
        <transform name="to_world">
            <rotate z="1" angle="30"/>
            <translate x="1.6" y="-2.2" z="0"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.75, 0.75, 0.75"/>
            </bsdf>
        </bsdf>
    </shape>
</scene>
