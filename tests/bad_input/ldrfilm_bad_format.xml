<scene version="3.0.0">
<sensor type="perspective">
<film type="ldrfilm"><string name="file_format" value="tiff"/></film>
</sensor>
</scene>
