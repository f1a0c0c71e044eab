<?xml version="1.0" encoding="utf-8"?>
<!-- A blackbody-lit scene (issue 20): two small spherical lights with
     Mitsuba's `blackbody` radiance (Planck's law in W m^-2 sr^-1 nm^-1, the
     scene in metres), a warm one at 2700 K and a hot one at 9000 K, over a
     grey floor and a white, a red and a blue diffuse sphere (sRGB
     reflectances, upsampled in spectral variants), a dark grey back wall.
     path, max_depth 4, box filter, 96x72. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="4"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, -4.2, 1.6" target="0, 0, 0.45" up="0, 0, 1"/>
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

    <shape type="sphere">
        <point name="center" x="-1.3" y="-0.4" z="1.7"/>
        <float name="radius" value="0.035"/>
        <emitter type="area">
            <spectrum type="blackbody" name="radiance">
                <float name="temperature" value="2700"/>
            </spectrum>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.4" y="-0.2" z="1.9"/>
        <float name="radius" value="0.006"/>
        <emitter type="area">
            <spectrum type="blackbody" name="radiance">
                <float name="temperature" value="9000"/>
            </spectrum>
        </emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5"/>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4"/>
            <rotate x="1" angle="90"/>
            <translate y="1.5"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="0" y="0.2" z="0.5"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-1.05" y="-0.2" z="0.35"/>
        <float name="radius" value="0.35"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.75, 0.12, 0.08"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.05" y="-0.3" z="0.35"/>
        <float name="radius" value="0.35"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.1, 0.25, 0.7"/>
        </bsdf>
    </shape>
</scene>
