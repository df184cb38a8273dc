"""The GLSL VTK 9.7.2 runs for its PBR terms, quoted (:data:`VTK_GLSL`): what pbrviz's ``vtk`` model reproduces.
"""

from __future__ import annotations



#: GLSL VTK 9.7.2 runs for the PBR terms, read from the shader program
#: (``ren_win.GetShaderCache().GetLastShaderBound().GetFragmentShader().GetSource()``)
#: after a render on Mesa llvmpipe. pbrviz's ``vtk`` model computes the same
#: terms; the variant ``vtk-bytes`` (:func:`vtk_bytes_model`) also follows VTK's
#: float32 operation order for D (kernels/ndf.cl ``D_ggx_vtk``), which matters
#: near the highlight peak of smooth surfaces. V_vtk's order
#: (``l sqrt(v^2 (1 - r^2) + r^2)`` vs VTK's ``l sqrt(r^2 + v (v - r^2 v))``),
#: Schlick's ``pow5`` vs ``pow(x, 5.0)`` and the point light's ``1/d^2`` vs
#: ``1/(len len)`` were left as they are: switching each to VTK's form changed
#: no pixel on the test scenes at 400x300 (and writing the normalisations as
#: ``v * rsqrt(v.v)`` matched slightly fewer pixels). What still differs (one
#: level, on 0-0.05 % of pixels) are rounding ties at the 8-bit step: llvmpipe
#: presumably evaluates GLSL pow() as exp2(y log2 x) with its own approximations.
VTK_GLSL = """\
const float PI = 3.14159265359;
const float recPI = 0.31830988618;
float D_GGX(float NdH, float roughness)
{
  float a = roughness * roughness;
  float a2 = a * a;
  float d = (NdH * a2 - NdH) * NdH + 1.0;
  float denom = max(PI * d * d, 1e-8);
  return a2 / denom;
}
float V_SmithCorrelated(float NdV, float NdL, float roughness)
{
  float a2 = roughness * roughness;
  float ggxV = NdL * sqrt(a2 + NdV * (NdV - a2 * NdV));
  float ggxL = NdV * sqrt(a2 + NdL * (NdL - a2 * NdL));
  return 0.5 / (ggxV + ggxL);
}
vec3 F_Schlick(vec3 F0, vec3 F90, float HdL)
{
  return F0 + (F90 - F0) * pow(1.0 - HdL, 5.0);
}
  ...
  vec3 N = normalVCVSOutput;            // normalize(interpolated), negated if !gl_FrontFacing
  vec3 V = normalize(-vertexVC.xyz);    // view coordinates: the camera is the origin
  float NdV = clamp(dot(N, V), 1e-5, 1.0);
  vec3 F0 = mix(vec3(baseF0Uniform), albedo, metallic);
  float f90 = clamp(dot(F0, vec3(50.0 * 0.33)), 0.0, 1.0);
  vec3 F90 = mix(vec3(f90), edgeTintUniform, metallic);
  // per light (positional):
    L = lightPositionVC0 - vertexVC.xyz;  distanceVC = length(L);  L = normalize(L);
    attenuation = 1.0 / (lightAttenuation0.x + lightAttenuation0.y * distanceVC
                         + lightAttenuation0.z * distanceVC * distanceVC);
    if (lightConeAngle0 < 90.0) { coneDot = dot(-L, lightDirectionVC0);
      attenuation *= coneDot >= cos(radians(lightConeAngle0)) ? pow(coneDot, lightExponent0) : 0.0; }
  // per light (directional): L = -lightDirectionVC0; attenuation = 1.0;
  H = normalize(V + L);
  NdL = clamp(dot(N, L), 1e-5, 1.0);  NdH = clamp(dot(N, H), 1e-5, 1.0);  HdL = clamp(dot(H, L), 1e-5, 1.0);
  radiance = lightColor0 * attenuation;
  specular = (D_GGX(NdH, r) * V_SmithCorrelated(NdV, NdL, r)) * F_Schlick(F0, F90, HdL);
  diffuse = (1.0 - metallic) * (1.0 - F) * (albedo * recPI);
  Lo += radiance * (diffuse + specular) * NdL;
  ...
  color = Lo;  color = mix(color, color * ao, aoStrengthUniform);  // ao = 1
  fragOutput0.rgb = pow(color, vec3(1.0/2.2));
"""
