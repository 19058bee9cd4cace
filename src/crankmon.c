/* crankmon.c — the program: options, the engine, the recording, and the batch run.
 * Exit statuses follow sysexits.h (FORMATS.md §6). */
#include <config.h>

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sysexits.h>

#include <gsl/gsl_errno.h>

#include "io/diag.h"
#include "io/engine_ini.h"
#include "io/recording.h"
#include "io/results.h"
#include "lib/analysis.h"

#define DEFAULT_ENGINE "ddc-6v92ta"
#define DEFAULT_RECORDING "healthy"

static void usage(FILE *fp)
{
    fprintf(fp,
            "Usage: crankmon [OPTION]... [RECORDING]\n"
            "Tell from the flywheel speed how each cylinder of an engine fires.\n"
            "\n"
            "RECORDING is a directory holding speed.csv (and pressure.csv from a test cell\n"
            "with pressure transducers), or '-' for speed rows on standard input. Without\n"
            "it, the bundled healthy recording is analysed.\n"
            "\n"
            "  -e, --engine NAME|FILE   engine description (default %s)\n"
            "  -b, --batch              no screen: analyse, write results, exit\n"
            "  -o, --output FILE        results per cycle ('-' = standard output, the default)\n"
            "      --format csv|json    results as CSV (default) or JSON lines\n"
            "  -h, --help               show this help and exit\n"
            "  -V, --version            show the version and exit\n"
            "\n"
            "Exit status: 0 success, 64 usage error, 65 bad data that stopped the run,\n"
            "66 input not found, 74 I/O error, 78 bad engine file.\n"
            "See crankmon(1).\n",
            DEFAULT_ENGINE);
}

static const char *base_name(const char *path, char *buf, size_t n)
{
    const char *s = strrchr(path, '/');
    snprintf(buf, n, "%s", s ? s + 1 : path);
    size_t len = strlen(buf);
    if (len > 4 && strcmp(buf + len - 4, ".ini") == 0)
        buf[len - 4] = '\0';
    return buf;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        {"engine", required_argument, NULL, 'e'}, {"batch", no_argument, NULL, 'b'},
        {"output", required_argument, NULL, 'o'}, {"format", required_argument, NULL, 'F'},
        {"help", no_argument, NULL, 'h'},         {"version", no_argument, NULL, 'V'},
        {NULL, 0, NULL, 0}};
    const char *engine_arg = DEFAULT_ENGINE, *output = "-";
    int format = CM_FMT_CSV, batch = 0, c;

    gsl_set_error_handler_off(); /* every GSL status is checked where it is returned */
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":e:bo:hV", opts, NULL)) != -1) {
        switch (c) {
        case 'e':
            engine_arg = optarg;
            break;
        case 'b':
            batch = 1;
            break;
        case 'o':
            output = optarg;
            break;
        case 'F':
            if (strcmp(optarg, "csv") == 0)
                format = CM_FMT_CSV;
            else if (strcmp(optarg, "json") == 0)
                format = CM_FMT_JSON;
            else {
                fprintf(stderr, "crankmon: --format: '%s' is not csv or json\n", optarg);
                return EX_USAGE;
            }
            break;
        case 'h':
            usage(stdout);
            return 0;
        case 'V':
            printf("crankmon %s\n", PACKAGE_VERSION);
            return 0;
        case ':':
            fprintf(stderr, "crankmon: option '%s' needs an argument\n", argv[optind - 1]);
            fprintf(stderr, "Try 'crankmon --help'.\n");
            return EX_USAGE;
        default:
            fprintf(stderr, "crankmon: unknown option '%s'\n", argv[optind - 1]);
            fprintf(stderr, "Try 'crankmon --help'.\n");
            return EX_USAGE;
        }
    }
    if (argc - optind > 1) {
        fprintf(stderr, "crankmon: one recording at a time ('%s' is extra)\n", argv[optind + 1]);
        return EX_USAGE;
    }
    char defrec[4096];
    const char *recpath = optind < argc ? argv[optind] : NULL;
    if (!recpath) {
        snprintf(defrec, sizeof defrec, "%s/data/%s", cm_datadir(), DEFAULT_RECORDING);
        recpath = defrec;
    }
    if (!batch)
        fprintf(stderr, "crankmon: the screen is not built yet; analysing in batch mode\n");

    char epath[4096], ename[4096];
    cm_engine eng;
    if (cm_engine_load(cm_engine_path(engine_arg, epath, sizeof epath), &eng))
        return EX_CONFIG;
    base_name(epath, ename, sizeof ename);

    int st;
    cm_rec *rec = cm_rec_open(recpath, &eng, 0, &st);
    if (!rec)
        return -st;
    cm_analysis *an = cm_analysis_alloc(&eng);
    if (!an) {
        fprintf(stderr, "crankmon: out of memory\n");
        cm_rec_close(rec);
        return EX_OSERR;
    }
    cm_out *out = cm_out_open(output, format);
    if (!out) {
        cm_analysis_free(an);
        cm_rec_close(rec);
        return EX_IOERR;
    }

    int status = 0, warned = 0;
    const cm_cycle *cy;
    for (;;) {
        int rc = cm_rec_next(rec, &cy);
        if (!warned && cm_rec_meta(rec)->engine[0]) {
            warned = 1;
            if (strcmp(cm_rec_meta(rec)->engine, ename) != 0)
                cm_diag(cm_rec_speed_path(rec), 0,
                        "recorded on engine '%s', analysed as '%s' (option --engine)",
                        cm_rec_meta(rec)->engine, ename);
        }
        if (rc == CM_REC_END)
            break;
        if (rc < 0) {
            status = -rc;
            break;
        }
        cm_result res;
        if (!cm_analysis_cycle(an, cy->cycle, cy->omega, cy->has_p ? cy->p : NULL, cy->rpm,
                               &res))
            continue;
        if (res.why)
            cm_diag(cm_rec_speed_path(rec), cy->line, "cycle %ld: no identification: %s",
                    cy->cycle, res.why);
        if (cm_out_row(out, &res)) {
            status = EX_IOERR;
            break;
        }
    }
    const cm_rec_counts *k = cm_rec_counts_get(rec);
    if (k->skipped || k->pressure_bad)
        fprintf(stderr,
                "crankmon: %ld cycles analysed, %ld skipped as bad, %ld without pressures\n",
                k->cycles, k->skipped, k->pressure_bad);
    if (status == 0 && k->cycles == 0) {
        cm_diag(cm_rec_speed_path(rec), 0, "no whole cycle to analyse");
        status = EX_DATAERR;
    }
    if (cm_out_close(out) && status == 0)
        status = EX_IOERR;
    cm_analysis_free(an);
    cm_rec_close(rec);
    return status;
}
