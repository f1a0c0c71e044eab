<scene version="3.0.0">
<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="gaussian"><float name="stddev" value="-0.5"/></rfilter></film></sensor>
</scene>
