<scene version="3.0.0">
    <emitter type="constant"/>
    <shape type="sphere">
        <bsdf type="twosided"><boolean name="allow_transmission" value="true"/>
            <bsdf type="thindielectric"/>
        </bsdf>
    </shape>
</scene>
