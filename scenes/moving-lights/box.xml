<?xml version="1.0" encoding="utf-8"?>
<!-- The Cornell box of ../cornell-box.xml without its light (included by the scenes here). -->
<scene version="3.0.0">
    <bsdf type="diffuse" id="white">
        <rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/>
    </bsdf>
    <bsdf type="diffuse" id="green">
        <rgb name="reflectance" value="0.105421, 0.37798, 0.076425"/>
    </bsdf>
    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.570068, 0.0430135, 0.0443706"/>
    </bsdf>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <matrix value="1 0 0 0  0 0 1 -1  0 -1 0 0  0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="ceiling">
        <transform name="to_world">
            <matrix value="1 0 0 0  0 0 -1 1  0 1 0 0  0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="back">
        <transform name="to_world">
            <matrix value="1 0 0 0  0 1 0 0  0 0 1 -1  0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="green-wall">
        <transform name="to_world">
            <matrix value="0 0 -1 1  0 1 0 0  1 0 0 0  0 0 0 1"/>
        </transform>
        <ref id="green"/>
    </shape>
    <shape type="rectangle" id="red-wall">
        <transform name="to_world">
            <matrix value="0 0 1 -1  0 1 0 0  -1 0 0 0  0 0 0 1"/>
        </transform>
        <ref id="red"/>
    </shape>
    <shape type="cube" id="small-box">
        <transform name="to_world">
            <matrix value="0.286891 0 -0.087712 0.335  0 0.3 0 -0.7  0.087712 0 0.286891 0.38  0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="large-box">
        <transform name="to_world">
            <matrix value="0.28491 0 0.093949 -0.33  0 0.61 0 -0.4  -0.093949 0 0.28491 -0.28  0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
</scene>
