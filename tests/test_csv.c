/* test_csv.c — the number parser's fast path gives exactly what strtod gives, and strict
 * parsing refuses what is not a whole, finite number. */
#include <string.h>

#include "check.h"
#include "io/csv.h"

int main(void)
{
    /* random decimals of the shapes recordings have, and some edge cases */
    unsigned long long x = 88172645463325252ULL;
    int same = 0, n = 0;
    for (int i = 0; i < 200000; i++) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        char s[64];
        int intd = (int)(x % 7), fracd = (int)((x >> 8) % 10);
        unsigned long long a = (x >> 16) % 10000000ULL, b = (x >> 24) % 10000000000ULL;
        snprintf(s, sizeof s, "%s%llu.%0*llu", (x >> 40) & 1 ? "-" : "",
                 a % (intd ? 1ULL << (3 * intd) : 1), fracd, fracd ? b % 10000000000ULL : 0ULL);
        if (!fracd)
            s[strlen(s) - 1] = '\0'; /* "12." and "12" both */
        double v, w = strtod(s, NULL);
        n++;
        if (cm_parse_double(s, &v) == 0 && memcmp(&v, &w, sizeof v) == 0)
            same++;
        else
            fprintf(stderr, "differs: '%s' %.17g %.17g\n", s, v, w);
    }
    CHECK(same == n, "fast path equals strtod bit for bit: %d of %d", same, n);
    const char *good[] = {"0",
                          "-0",
                          "4237",
                          "0.0004237",
                          "11.0817",
                          "1e7",
                          "1.5E-3",
                          ".5",
                          "5.",
                          "+3",
                          "123456789012345678",
                          "0.000000000000000001"};
    for (size_t i = 0; i < sizeof good / sizeof *good; i++) {
        double v;
        CHECK(cm_parse_double(good[i], &v) == 0 && v == strtod(good[i], NULL), "'%s' parses",
              good[i]);
    }
    const char *bad[] = {"",    "-",    ".",     "1.2.3", "12a", "nan",
                         "inf", "-inf", "1e400", "0x10",  "1,5", " 1"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        double v;
        CHECK(cm_parse_double(bad[i], &v) != 0, "'%s' refused", bad[i]);
    }
    long l;
    CHECK(cm_parse_long("117", 0, 117, &l) == 0 && l == 117, "117 in 0..117");
    CHECK(cm_parse_long("118", 0, 117, &l) != 0, "118 outside 0..117");
    CHECK(cm_parse_long("1.0", 0, 117, &l) != 0, "1.0 is not a whole number");
    return check_summary("test_csv");
}
