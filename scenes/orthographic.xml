<?xml version="1.0" encoding="utf-8"?>
<!-- An orthographic view of the objects in sensor-objects.xml from above at
     an angle: to_world's scale of 3 makes the film span 6 × 4.5 scene units. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="orthographic">
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="50"/>
        <transform name="to_world">
            <scale x="3" y="3"/>
            <lookat origin="5, -5, 5" target="0, 0, 0.5" up="0, 0, 1"/>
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

    <include filename="sensor-objects.xml"/>
</scene>
