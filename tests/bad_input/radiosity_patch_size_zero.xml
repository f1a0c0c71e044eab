<scene version="3.0.0">
<integrator type="radiosity"><float name="patch_size" value="0"/></integrator>
</scene>
