<scene version="3.0.0">
	<!-- scale, then rotate 90 degrees about +z, then translate -->
	<shape type="rectangle" id="Composed">
		<transform name="to_world">
			<scale x="2" y="3" z="4"/>
			<rotate z="1" angle="90"/>
			<translate x="1" y="2" z="3"/>
		</transform>
	</shape>
	<shape type="rectangle" id="Uniform">
		<transform name="to_world">
			<scale value="0.5"/>
			<translate value="1 -2 3"/>
		</transform>
	</shape>
	<shape type="rectangle" id="HalfTurn">
		<transform name="to_world">
			<rotate value="1, 1, 0" angle="180"/>
		</transform>
	</shape>
	<shape type="rectangle" id="Matrix3">
		<transform name="to_world">
			<matrix value="1 2 0  0 1 0  3 0 1"/>
		</transform>
	</shape>
	<shape type="rectangle" id="Identity">
		<transform name="to_world"/>
	</shape>
	<sensor type="perspective">
		<transform name="to_world">
			<lookat origin="1, 1, 1" target="4, 5, 1" up="0, 0, 1"/>
			<translate z="2"/>
		</transform>
	</sensor>
</scene>
