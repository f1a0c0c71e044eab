<scene version="3.0.0">
<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="tent"><float name="radius" value="0"/></rfilter></film></sensor>
</scene>
