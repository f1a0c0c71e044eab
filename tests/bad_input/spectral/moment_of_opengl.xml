<scene version="3.0.0">
    <integrator type="moment">
        <integrator type="opengl"/>
    </integrator>
    <emitter type="point"><point name="position" x="0" y="0" z="3"/></emitter>
    <shape type="sphere"/>
</scene>
