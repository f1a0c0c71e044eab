<?xml version="1.0" encoding="utf-8"?>
<!-- A headlamp: a point light at the viewpoint, moving with it (its position is the camera's parameters).
     Animate with penumbra render with frames N and -D name=A:B (README: "Moving lights");
     as written (the <default> values) it is a still Cornell box, also for Mitsuba. -->
<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="res" value="96"/>
    <default name="max_depth" value="8"/>
    <!-- path, or radiosity (patch_count patches, display gouraud or final_gather) -->
    <default name="integrator" value="path"/>
    <default name="patch_count" value="300"/>
    <default name="display" value="gouraud"/>
    <default name="cam_x" value="0"/>
    <default name="cam_y" value="0"/>
    <default name="cam_z" value="3.9"/>

    <include filename="integrator-$integrator.xml"/>

    <sensor type="perspective">
        <string name="fov_axis" value="smaller"/>
        <float name="near_clip" value="0.001"/>
        <float name="far_clip" value="100.0"/>
        <float name="fov" value="39.3077"/>
        <transform name="to_world">
            <lookat origin="$cam_x, $cam_y, $cam_z" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <include filename="box.xml"/>
    <emitter type="point">
        <point name="position" x="$cam_x" y="$cam_y" z="$cam_z"/>
        <rgb name="intensity" value="30, 24, 16"/>
    </emitter>
</scene>
