<?xml version="1.0" encoding="utf-8"?>
<!-- Depth of field: a thinlens camera focused on the middle (green) sphere;
     the near red sphere, the far blue one and the floor's checkers blur.
     The objects are in sensor-objects.xml. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="thinlens">
        <float name="fov" value="40"/>
        <float name="aperture_radius" value="0.25"/>
        <float name="focus_distance" value="6.2"/>
        <transform name="to_world">
            <lookat origin="0, -6, 2" target="0, 0, 0.5" up="0, 0, 1"/>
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
