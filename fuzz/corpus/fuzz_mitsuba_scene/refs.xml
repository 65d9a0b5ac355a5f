<scene version="3.0.0">
	<shape type="rectangle" id="Before">
		<ref id="Later"/>
	</shape>
	<bsdf type="twosided" id="Later">
		<bsdf type="diffuse">
			<rgb name="reflectance" value="0.2"/>
		</bsdf>
	</bsdf>
	<bsdf type="twosided" id="Wrapped">
		<ref id="OneSided"/>
	</bsdf>
	<bsdf type="diffuse" id="OneSided">
		<float name="reflectance" value="0.4"/>
	</bsdf>
	<shape type="cube" id="Box">
		<ref id="Wrapped"/>
	</shape>
	<shape type="rectangle" id="Nested">
		<bsdf type="diffuse">
			<rgb name="reflectance" value="0.1, 0.2, 0.3"/>
		</bsdf>
	</shape>
	<shape type="rectangle" id="NoBsdf"/>
	<shape type="rectangle" id="AlsoNoBsdf"/>
</scene>
