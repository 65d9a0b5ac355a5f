<?xml version="1.0" encoding="utf-8"?>
<!-- a Mitsuba 0.6 file: camelCase parameter names and lookAt, upgraded as Mitsuba 3 does -->
<scene version="0.6.0">
	<integrator type="path">
		<integer name="maxDepth" value="5"/>
	</integrator>
	<sensor type="perspective">
		<string name="fovAxis" value="y"/>
		<float name="fov" value="45"/>
		<transform name="toWorld">
			<lookAt origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/>
		</transform>
		<sampler type="independent">
			<integer name="sampleCount" value="32"/>
		</sampler>
	</sensor>
	<bsdf type="diffuse" id="Old">
		<rgb name="diffuseReflectance" value="0.5, 0.25, 0.125"/>
	</bsdf>
</scene>
