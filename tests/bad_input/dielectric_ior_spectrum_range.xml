<scene version="3.0.0">
<shape type="sphere"><bsdf type="dielectric">
<spectrum name="int_ior" value="400:1.53, 700:1.51"/></bsdf></shape>
</scene>
