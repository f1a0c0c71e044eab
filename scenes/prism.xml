<?xml version="1.0" encoding="utf-8"?>
<!-- Dispersion (issue 20). Written by `python3 -m compare.prism` (see its
     docstring); do not edit by hand.

     A 45-degree prism of Schott SF11 (meshes/prism.obj) in front of the
     camera, turned so that the central ray passes it at minimum deviation
     D0 = 41.5413 deg at 550 nm; three thin vertical emitting bars
     far behind it along D0 - 7, D0, D0 + 7 deg, radiance $light. Seen
     through the prism, each bar's edges spread into a spectrum.
     -D glass=dispersive (default): int_ior is SF11's n(lambda)
     (spectra/ior/SF11.spd; a penumbra extension, spectral mode refracts
     each wavelength with its own index; RGB mode uses n_d);
     -D glass=constant: int_ior = $ior (default 1.78472, SF11's n_d), what
     Mitsuba 3.9.1 can render. -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="height" value="64"/>
    <default name="glass" value="dispersive"/>
    <default name="ior" value="1.78472"/>
    <default name="light" value="spectra/d65.spd"/>

    <integrator type="path">
        <integer name="max_depth" value="16"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="24"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="$height"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <include filename="prism/glass-$glass.xml"/>

    <shape type="obj">
        <string name="filename" value="meshes/prism.obj"/>
        <boolean name="face_normals" value="true"/>
        <ref id="glass"/>
    </shape>

    <shape type="rectangle" id="bar-0">
        <transform name="to_world">
            <scale x="7.5" y="4000.0"/>
            <lookat origin="-2269.084068, 0, 3302.303524" target="-1.085681, 0, 7.431248" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <spectrum name="radiance" filename="$light"/>
        </emitter>
    </shape>
    <shape type="rectangle" id="bar-1">
        <transform name="to_world">
            <scale x="7.5" y="4000.0"/>
            <lookat origin="-2653.722673, 0, 3001.344571" target="-1.085681, 0, 7.431248" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <spectrum name="radiance" filename="$light"/>
        </emitter>
    </shape>
    <shape type="rectangle" id="bar-2">
        <transform name="to_world">
            <scale x="7.5" y="4000.0"/>
            <lookat origin="-2998.816570, 0, 2655.753267" target="-1.085681, 0, 7.431248" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <spectrum name="radiance" filename="$light"/>
        </emitter>
    </shape>
</scene>
