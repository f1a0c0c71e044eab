<scene version="3.0.0">
    <emitter type="constant"/>
    <shape type="sphere">
        <bsdf type="mask">
            <float name="opacity" value="0.5"/>
            <bsdf type="diffuse"/>
        </bsdf>
    </shape>
</scene>
