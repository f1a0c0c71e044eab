<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 19's root-finding shapes. Left: an `implicit` Goursat surface (the
     "tangle cube" x⁴ + y⁴ + z⁴ − 5(x² + y² + z²) + 11.8 = 0, a quartic no
     triangle mesh describes exactly), intersected by interval bisection and
     interval Newton, normals ∇f/|∇f| by dual numbers. Right: a `parametric`
     Möbius strip x(u, v) = ((1 + u cos(v/2)) cos v, (1 + u cos(v/2)) sin v,
     u sin(v/2)) (one-sided, so a two-sided BSDF), an adaptive tessellation
     polished by Newton, normals ∂x/∂u × ∂x/∂v. On a grey floor under a
     rectangle area light, path traced. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, -7, 3.5" target="0, 0, 0.7" up="0, 0, 1"/>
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

    <!-- Floor: 10 x 10, grey. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="5"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
    </shape>

    <!-- Light: 3 x 3 at height 6, facing down. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="1.5"/>
            <rotate x="1" angle="180"/>
            <translate x="-1" y="-2" z="6"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="6, 6, 6"/>
        </emitter>
    </shape>

    <!-- The tangle cube, in [-2.5, 2.5]³ scaled by 0.33, resting on the floor. -->
    <shape type="implicit">
        <string name="function" value="x^4 + y^4 + z^4 - 5*(x^2 + y^2 + z^2) + 11.8"/>
        <point name="bbox_min" x="-2.5" y="-2.5" z="-2.5"/>
        <point name="bbox_max" x="2.5" y="2.5" z="2.5"/>
        <transform name="to_world">
            <rotate z="1" angle="25"/>
            <scale value="0.33"/>
            <translate x="-1.3" y="0" z="0.9"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.75, 0.45, 0.2"/>
        </bsdf>
    </shape>

    <!-- The Möbius strip, half-width 0.4, standing tilted. -->
    <shape type="parametric">
        <string name="x" value="(1 + u*cos(v/2)) * cos(v)"/>
        <string name="y" value="(1 + u*cos(v/2)) * sin(v)"/>
        <string name="z" value="u * sin(v/2)"/>
        <float name="u_min" value="-0.4"/>
        <float name="u_max" value="0.4"/>
        <float name="v_min" value="0"/>
        <float name="v_max" value="6.283185307179586"/>
        <transform name="to_world">
            <rotate x="1" angle="60"/>
            <scale value="0.9"/>
            <translate x="1.4" y="0.3" z="1.1"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.2, 0.4, 0.75"/>
            </bsdf>
        </bsdf>
    </shape>
</scene>
