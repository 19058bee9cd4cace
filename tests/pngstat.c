/* pngstat.c — what a PNG holds, for tests/report_plot.sh: "WIDTH HEIGHT COLOURS INK" where
 * COLOURS is the number of distinct colours and INK the fraction of pixels that are not the
 * corner pixel's (the paper's); with R G B, a fifth figure: the fraction of pixels of
 * exactly that colour. Exit 1 when the file is not a PNG it can read. */
#include <png.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int cmp(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    if (argc != 2 && argc != 5) {
        fprintf(stderr, "usage: pngstat FILE.png [R G B]\n");
        return 2;
    }
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&im, argv[1])) {
        fprintf(stderr, "pngstat: %s: %s\n", argv[1], im.message);
        return 1;
    }
    im.format = PNG_FORMAT_RGB;
    size_t n = (size_t)im.width * im.height;
    unsigned char *px = malloc(PNG_IMAGE_SIZE(im));
    uint32_t *c = malloc(n * sizeof *c);
    if (!px || !c || !png_image_finish_read(&im, NULL, px, 0, NULL)) {
        fprintf(stderr, "pngstat: %s: %s\n", argv[1], px && c ? im.message : "out of memory");
        return 1;
    }
    uint32_t want = 0;
    if (argc == 5)
        want =
            (uint32_t)atoi(argv[2]) << 16 | (uint32_t)atoi(argv[3]) << 8 | (uint32_t)atoi(argv[4]);
    size_t ink = 0, match = 0;
    for (size_t i = 0; i < n; i++) {
        c[i] = (uint32_t)px[3 * i] << 16 | (uint32_t)px[3 * i + 1] << 8 | px[3 * i + 2];
        ink += c[i] != c[0];
        match += c[i] == want;
    }
    qsort(c, n, sizeof *c, cmp);
    size_t distinct = n > 0;
    for (size_t i = 1; i < n; i++)
        distinct += c[i] != c[i - 1];
    printf("%u %u %zu %.4f", im.width, im.height, distinct, n ? (double)ink / n : 0.0);
    if (argc == 5)
        printf(" %.4f", n ? (double)match / n : 0.0);
    printf("\n");
    free(px);
    free(c);
    return 0;
}
