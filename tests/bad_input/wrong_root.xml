<shape type="sphere"/>
