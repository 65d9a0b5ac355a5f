<scene version="3.0.0">
	<default name="red" value="0.8 0.1 0.1"/>
	<include filename="parts/materials.xml"/>
	<shape type="rectangle" id="Floor">
		<ref id="Red"/>
	</shape>
	<include filename="parts/mesh_shape.xml"/>
</scene>
