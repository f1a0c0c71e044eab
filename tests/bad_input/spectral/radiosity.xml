<scene version="3.0.0">
    <integrator type="radiosity"/>
    <emitter type="point"><point name="position" x="0" y="0" z="3"/></emitter>
    <shape type="rectangle"/>
</scene>
