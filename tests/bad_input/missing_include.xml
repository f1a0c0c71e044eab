<scene version="3.0.0">
<include filename="does_not_exist.xml"/>
</scene>
