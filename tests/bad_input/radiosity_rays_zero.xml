<scene version="3.0.0">
<integrator type="radiosity"><string name="form_factors" value="rays"/><integer name="rays" value="0"/></integrator>
</scene>
