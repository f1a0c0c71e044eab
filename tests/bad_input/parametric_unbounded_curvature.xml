<scene version="3.0.0"><sensor type="perspective"><float name="fov" value="45"/><transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/></transform><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
<shape type="parametric"><string name="x" value="u"/><string name="y" value="v"/><string name="z" value="sqrt(u)"/></shape>
</scene>
