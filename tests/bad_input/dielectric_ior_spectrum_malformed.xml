<scene version="3.0.0">
<shape type="sphere"><bsdf type="dielectric">
<spectrum name="ext_ior" value="360:1.0, 600 1.0, 830:1.0"/></bsdf></shape>
</scene>
