<scene version="3.0.0">
<shape type="sphere"><bsdf type="dielectric">
<spectrum name="int_ior" value="360:1.52, 600:0, 830:1.51"/></bsdf></shape>
</scene>
