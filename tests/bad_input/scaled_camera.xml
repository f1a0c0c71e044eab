<scene version="3.0.0">
<sensor type="perspective"><transform name="to_world"><scale value="2"/></transform></sensor>
</scene>
