/* eval.cl -- launch wrappers that evaluate a model on arrays of directions
 * in the z-up shading frame (pbrviz.eval_brdf / eval_terms, backend="opencl"). */
#include "brdf.cl"

__kernel void eval_brdf_kernel(global const float* wi, global const float* wo,
                               global const float* materials, global const int* mat_id,
                               int n_items, global float* f_out, global float* terms_out)
{
    int i = get_global_id(0);
    if (i >= n_items) return;
    MaterialParams m = load_material(materials, mat_id[i]);
    float D, G; float3 F;
    float3 f = eval_model(vload3(i, wi), vload3(i, wo), (float3)(0.0f, 0.0f, 1.0f), m, &D, &G, &F);
    vstore3(f, i, f_out);
    terms_out[5 * i + 0] = D;
    terms_out[5 * i + 1] = G;
    terms_out[5 * i + 2] = F.x;
    terms_out[5 * i + 3] = F.y;
    terms_out[5 * i + 4] = F.z;
}
