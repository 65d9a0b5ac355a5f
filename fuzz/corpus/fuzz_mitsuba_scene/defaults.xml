<scene version="3.0.0">
	<default name="res" value="10"/>
	<default name="resx" value="320"/>
	<default name="resy" value="$res"/>
	<default name="resx" value="999"/>
	<default name="refl" value="0.25, 0.5, 0.75"/>
	<default name="kind" value="diffuse"/>
	<sensor type="perspective">
		<float name="fov" value="$res.5"/>
		<film type="hdrfilm">
			<integer name="width" value="$resx"/>
			<integer name="height" value="$resy0"/>
		</film>
	</sensor>
	<bsdf type="$kind" id="mat_$res">
		<rgb name="reflectance" value="$refl"/>
	</bsdf>
</scene>
