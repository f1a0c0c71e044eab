<scene version="3.0.0">
  <shape type="ply"><string name="filename" value="attributes.ply"/>
    <emitter type="area"><texture name="radiance" type="mesh_attribute"><string name="name" value="vertex_color"/></texture></emitter>
  </shape>
</scene>
