// shaderbench view helpers: _sb_pack() turns any scalar or vector value into the vec4 that
// a float32 view texel stores. The compiler picks the overload, so no type parsing is needed.
// Scalars fill .rgb and set alpha to 1; vec2 leaves .b at 0; bools become 1.0 or 0.0.
vec4 _sb_pack(float _sb_v) { return vec4(_sb_v, _sb_v, _sb_v, 1.0); }
vec4 _sb_pack(vec2 _sb_v) { return vec4(_sb_v, 0.0, 1.0); }
vec4 _sb_pack(vec3 _sb_v) { return vec4(_sb_v, 1.0); }
vec4 _sb_pack(vec4 _sb_v) { return _sb_v; }
vec4 _sb_pack(int _sb_v) { return _sb_pack(float(_sb_v)); }
vec4 _sb_pack(ivec2 _sb_v) { return _sb_pack(vec2(_sb_v)); }
vec4 _sb_pack(ivec3 _sb_v) { return _sb_pack(vec3(_sb_v)); }
vec4 _sb_pack(ivec4 _sb_v) { return vec4(_sb_v); }
vec4 _sb_pack(uint _sb_v) { return _sb_pack(float(_sb_v)); }
vec4 _sb_pack(uvec2 _sb_v) { return _sb_pack(vec2(_sb_v)); }
vec4 _sb_pack(uvec3 _sb_v) { return _sb_pack(vec3(_sb_v)); }
vec4 _sb_pack(uvec4 _sb_v) { return vec4(_sb_v); }
vec4 _sb_pack(bool _sb_v) { return _sb_pack(_sb_v ? 1.0 : 0.0); }
vec4 _sb_pack(bvec2 _sb_v) { return _sb_pack(vec2(_sb_v)); }
vec4 _sb_pack(bvec3 _sb_v) { return _sb_pack(vec3(_sb_v)); }
vec4 _sb_pack(bvec4 _sb_v) { return vec4(_sb_v); }
