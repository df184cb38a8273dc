/* frame_out.h -- how frame.cl writes a W-pixel group.
 *
 * Default: 8-bit RGB (3 bytes per pixel, rgb8_out) and a coverage byte
 * (mask_out: 1 covered, 0 background), two streams. FRAME_RGBA8=1: one
 * stream of RGBA8 (4 bytes per pixel in rgb8_out; alpha 255 covered, 0
 * background; mask_out unused), what a display texture takes as it is: one
 * 16-byte-lane store per 4 pixels, no byte shuffles. Either way the colour
 * bytes are the same.
 */
#ifndef PBRVIZ_FRAME_OUT_H
#define PBRVIZ_FRAME_OUT_H
#ifndef FRAME_RGBA8
#define FRAME_RGBA8 0
#endif
#if FRAME_RGBA8 && !defined(__ENDIAN_LITTLE__)
#error "FRAME_RGBA8 packs R, G, B, A into one little-endian uint per pixel"
#endif

/* msk: 0xff on covered lanes, 0 elsewhere (mask_u8) */
static PBRVIZ_FN void frame_store(UCHARW r, UCHARW g, UCHARW b, UCHARW msk, global uchar* rgb8_out,
                                  global uchar* mask_out, int j)
{
#if FRAME_RGBA8
#if PBRVIZ_WIDTH == 8
    uint8 px = convert_uint8(r) | (convert_uint8(g) << 8) | (convert_uint8(b) << 16) | (convert_uint8(msk) << 24);
    vstore8(as_float8(px), j, (global float*)rgb8_out);      /* the bits as they are: an unaligned store */
#else
    uint16 px = convert_uint16(r) | (convert_uint16(g) << 8) | (convert_uint16(b) << 16)
              | (convert_uint16(msk) << 24);
    vstore16(as_float16(px), j, (global float*)rgb8_out);
#endif
#else
    VSTOREW_U8(msk & (UCHARW)(1), j, mask_out);
    store_aos_u8(r, g, b, rgb8_out, j);
#endif
}
#endif
