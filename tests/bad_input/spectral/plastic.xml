<scene version="3.0.0">
    <emitter type="constant"/>
    <shape type="sphere">
        <bsdf type="plastic"/>
    </shape>
</scene>
