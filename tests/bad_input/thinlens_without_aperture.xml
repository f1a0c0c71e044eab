<scene version="3.0.0">
<sensor type="thinlens"><float name="fov" value="40"/></sensor>
</scene>
