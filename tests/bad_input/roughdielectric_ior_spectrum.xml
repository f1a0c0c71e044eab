<scene version="3.0.0">
<shape type="sphere"><bsdf type="roughdielectric">
<spectrum name="int_ior" value="360:1.52, 830:1.51"/></bsdf></shape>
</scene>
