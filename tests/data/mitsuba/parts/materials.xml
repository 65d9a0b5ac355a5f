<scene version="3.0.0">
	<bsdf type="diffuse" id="Red">
		<rgb name="reflectance" value="$red"/>
	</bsdf>
</scene>
