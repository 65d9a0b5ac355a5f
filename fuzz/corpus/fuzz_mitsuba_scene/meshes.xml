<scene version="3.0.0">
	<shape type="obj" id="Quad">
		<string name="filename" value="meshes/quad.obj"/>
	</shape>
	<shape type="obj" id="Tent">
		<string name="filename" value="meshes/tent.obj"/>
		<boolean name="flip_tex_coords" value="false"/>
	</shape>
	<shape type="obj" id="FacetedTent">
		<string name="filename" value="meshes/tent.obj"/>
		<boolean name="face_normals" value="TRUE"/>
	</shape>
	<shape type="ply" id="Tri">
		<string name="filename" value="meshes/tri.ply"/>
		<boolean name="flip_normals" value="true"/>
	</shape>
	<shape type="ply" id="FacetedTri">
		<string name="filename" value="meshes/tri.ply"/>
		<boolean name="face_normals" value="true"/>
	</shape>
	<shape type="sphere" id="Ball">
		<point name="center" x="1" y="2" z="3"/>
		<float name="radius" value="0.5"/>
	</shape>
	<shape type="sphere" id="PlacedBall">
		<transform name="to_world">
			<translate value="0, 0, 10"/>
		</transform>
		<point name="center" value="1 0 0"/>
		<integer name="radius" value="2"/>
	</shape>
	<shape type="disk" id="Disk"/>
</scene>
