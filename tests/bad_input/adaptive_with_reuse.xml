<scene version="3.0.0">
<integrator type="path"><boolean name="adaptive" value="true"/><integer name="reuse" value="2"/></integrator>
<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
</scene>
