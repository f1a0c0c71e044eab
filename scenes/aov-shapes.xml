<?xml version="1.0" encoding="utf-8"?>
<!-- The `aov` integrator on analytic shapes away from the origin (so world
     positions differ from penumbra's camera-centred render space): a sphere
     of radius 1 at (10, 20, 30) on a square floor (a rectangle mesh, 2
     triangles, at y = 19) and an emitting disk behind them (shape_index:
     Mitsuba orders shapes with area emitters first), under a constant sky,
     with a `path` image nested. Box filter, so each pixel is the mean of its
     samples' values over the pixel. Compared with Mitsuba 3.9.1 by
     tests/aov.rs against reference/aov-shapes.exr (compare/aov_reference.py). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="aov">
        <string name="aovs" value="dd:depth, pos:position, uv:uv, gn:geo_normal, nn:sh_normal, si:shape_index, pi:prim_index, alb:albedo"/>
        <integrator type="path" name="image">
            <integer name="max_depth" value="3"/>
        </integrator>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world">
            <lookat origin="11, 21.5, 35" target="10, 19.8, 30" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="48"/>
            <integer name="height" value="32"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="constant">
        <rgb name="radiance" value="0.5"/>
    </emitter>

    <shape type="sphere">
        <point name="center" x="10" y="20" z="30"/>
        <float name="radius" value="1"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.4, 0.6"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="4"/>
            <translate x="10" y="19" z="30"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7"/>
        </bsdf>
    </shape>

    <shape type="disk">
        <transform name="to_world">
            <scale value="1.5"/>
            <translate x="12.5" y="20.5" z="27"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="3"/>
        </emitter>
    </shape>
</scene>
