<scene version="3.0.0">
	<emitter type="point">
		<point name="position" value="1, 2, 3"/>
		<rgb name="intensity" value="10, 20, 30"/>
	</emitter>
	<emitter type="point">
		<transform name="to_world">
			<translate x="-1" y="5"/>
		</transform>
	</emitter>
	<emitter type="directional">
		<vector name="direction" x="0" y="-2" z="0"/>
		<rgb name="irradiance" value="3"/>
	</emitter>
	<emitter type="directional">
		<transform name="to_world">
			<lookat origin="0, 0, 0" target="1, 0, 0"/>
		</transform>
	</emitter>
	<emitter type="spot">
		<transform name="to_world">
			<lookat origin="0, 5, 0" target="0, 0, 0" up="0, 0, 1"/>
		</transform>
		<float name="cutoff_angle" value="30"/>
		<rgb name="intensity" value="100"/>
	</emitter>
	<emitter type="spot">
		<float name="beam_width" value="5"/>
	</emitter>
	<shape type="rectangle" id="Panel">
		<emitter type="area">
			<rgb name="radiance" value="1, 2, 3"/>
		</emitter>
	</shape>
	<shape type="rectangle" id="WhitePanel">
		<emitter type="area"/>
	</shape>
</scene>
