<?xml version="1.0" encoding="utf-8"?>
<!-- The prism's glass for scenes/prism.xml (-D glass=dispersive); written by `python3 -m compare.prism`. -->
<scene version="3.0.0">
    <bsdf type="dielectric" id="glass">
        <spectrum name="int_ior" filename="spectra/ior/SF11.spd"/>
        <string name="ext_ior" value="vacuum"/>
    </bsdf>
</scene>
