<?xml version="1.0" encoding="utf-8"?>
<!-- The objects of the sensor scenes (thinlens.xml, orthographic.xml): three
     diffuse spheres at different depths on a checkerboard floor under a
     directional light and a uniform sky (the including files choose the
     integrator: path tracing to depth 3). -->
<scene version="3.0.0">
    <emitter type="directional">
        <vector name="direction" x="0.4" y="0.6" z="-1"/>
        <rgb name="irradiance" value="2.5, 2.4, 2.2"/>
    </emitter>
    <emitter type="constant">
        <rgb name="radiance" value="0.35, 0.4, 0.5"/>
    </emitter>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="6"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.75, 0.7"/>
                <rgb name="color1" value="0.15, 0.2, 0.3"/>
                <transform name="to_uv">
                    <scale value="12"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="-1.2" y="-2" z="0.5"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8, 0.2, 0.15"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0" z="0.5"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.7, 0.25"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.3" y="2.5" z="0.5"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.3, 0.85"/>
        </bsdf>
    </shape>
</scene>
