<scene version="3.0.0">
	<bsdf type="dielectric" id="Water">
		<string name="int_ior" value="water"/>
		<rgb name="specular_transmittance" value="0.9, 0.95, 1"/>
	</bsdf>
	<bsdf type="thindielectric" id="Pane">
		<float name="int_ior" value="1.5"/>
	</bsdf>
	<bsdf type="roughdielectric" id="Frosted">
		<float name="alpha_u" value="0.1"/>
		<float name="alpha_v" value="0.3"/>
	</bsdf>
	<shape type="sphere"><ref id="Water"/></shape>
	<sensor type="perspective"/>
</scene>
