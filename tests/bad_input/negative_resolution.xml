<scene version="3.0.0">
<sensor type="perspective"><film type="hdrfilm"><integer name="height" value="-64"/></film></sensor>
</scene>
