/* test_engine.c — the engine file: the shipped engines load with the values of crankmon-model(7),
 * and every kind of bad key is rejected with "FILE:LINE: key: what is wrong". */
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "io/diag.h"
#include "lib/engine.h"

static char last[1024];
static int nmsg;
static void sink(void *ctx, const char *msg)
{
    (void)ctx;
    if (!nmsg)
        snprintf(last, sizeof last, "%s", msg);
    nmsg++;
}

static char good[64][256];
static int ngood;

static void read_good(void)
{
    char path[4096];
    const char *src = getenv("srcdir");
    snprintf(path, sizeof path, "%s/share/engines/ddc-6v92ta.ini", src ? src : ".");
    FILE *fp = fopen(path, "r");
    if (!fp)
        exit(99);
    while (ngood < 64 && fgets(good[ngood], sizeof good[0], fp))
        ngood++;
    fclose(fp);
}

/* Write the good file with the line starting with `key` replaced by `repl` (NULL: deleted),
 * or with `repl` appended at the end when key is NULL; returns the 1-based line number of
 * the change. */
static int write_variant(const char *path, const char *key, const char *repl)
{
    FILE *fp = fopen(path, "w");
    int at = 0, n = 0;
    for (int i = 0; i < ngood; i++) {
        if (key && !at && strncmp(good[i], key, strlen(key)) == 0 &&
            (good[i][strlen(key)] == ' ' || good[i][strlen(key)] == '=')) {
            at = n + 1;
            if (repl) {
                fprintf(fp, "%s\n", repl);
                n++;
            }
            continue;
        }
        fputs(good[i], fp);
        n++;
    }
    if (!key) {
        fprintf(fp, "%s\n", repl);
        at = n + 1;
    }
    fclose(fp);
    return at;
}

/* 1-based line of the good file that starts with `key` */
static int line_of(const char *key)
{
    for (int i = 0; i < ngood; i++)
        if (strncmp(good[i], key, strlen(key)) == 0)
            return i + 1;
    return -1;
}

/* `line_delta` is the line of the message relative to the changed line */
static void expect_bad(const char *key, const char *repl, const char *msgkey, int line_delta,
                       const char *what)
{
    char path[] = "/tmp/cm-engine-XXXXXX";
    int fd = mkstemp(path);
    close(fd);
    int at = write_variant(path, key, repl);
    cm_engine e;
    nmsg = 0;
    last[0] = 0;
    int rc = cm_engine_load(path, &e);
    char want[512];
    snprintf(want, sizeof want, "%s:%d: %s: %s", path, at + line_delta, msgkey, what);
    CHECK(rc == -1, "%s = '%s' accepted", key ? key : "(appended)", repl ? repl : "(deleted)");
    CHECK(strncmp(last, want, strlen(want)) == 0, "message '%s', want '%s...'", last, want);
    unlink(path);
}

int main(void)
{
    cm_diag_set_sink(sink, NULL);
    cm_engine e;
    check_load_engine("ddc-6v92ta", &e);
    CHECK(e.ncyl == 6 && e.strokes == 2 && e.teeth == 118, "6 cylinders, 2 strokes, 118 teeth");
    CHECK_NEAR(e.r, 0.0635, 1e-15, "crank radius [m]");
    CHECK_NEAR(e.je, 4.004, 1e-15, "J_E [kg m^2]");
    CHECK_NEAR(e.phase[3], 176.5 * M_PI / 180, 1e-15, "phase of 2R [rad]");
    CHECK_NEAR(e.pstep, 0.5 * M_PI / 180, 1e-15, "pressure step [rad]");
    CHECK_NEAR(e.tpl.pmax, 11e6, 1e-6, "template Pmax [Pa]");
    CHECK_NEAR(e.tpl.peak, 6.5 * M_PI / 180, 1e-15, "template peak [rad]");
    CHECK(strcmp(e.label[5], "1R") == 0, "label of the sixth cylinder is 1R");
    CHECK(cm_engine_cycle_points(&e) == 720, "720 pressure points a cycle");
    CHECK_NEAR(cm_engine_min_inertia(&e), 4.004 + 0.0, 0.2, "J(theta) near J_E");
    CHECK_NEAR(e.crank_mode_hz, 670, 0, "crank's first mode [Hz]");
    cm_engine e4;
    check_load_engine("inline6-4s", &e4);
    CHECK(e4.crank_mode_hz == 0, "no crank_mode_Hz: a rigid crank (0)");
    CHECK(cm_engine_cycle_teeth(&e4) == 120 && cm_engine_cycle_points(&e4) == 1440,
          "four-stroke: 120 teeth and 1440 pressure points a cycle");

    read_good();
    expect_bad("crank_radius_m", NULL, "crank_radius_m",
               line_of("[engine]") - line_of("crank_radius_m"), "missing from [engine]");
    expect_bad("crank_radius_m", "crank_radius_m = -0.1", "crank_radius_m", 0, "-0.1 is out");
    expect_bad("crank_radius_m", "crank_radius_m = 0", "crank_radius_m", 0, "0 is out");
    expect_bad("crank_radius_m", "crank_radius_m = abc", "crank_radius_m", 0, "not a number");
    expect_bad("crank_radius_m", "crank_radius_m = nan", "crank_radius_m", 0, "not a number");
    expect_bad("cylinders", "cylinders = 6.5", "cylinders", 0, "not a whole number");
    expect_bad("cylinders", "cylinders = 0", "cylinders", 0, "0 is out of range");
    expect_bad("cylinders", "cylinders = 5", "phase_deg",
               line_of("phase_deg") - line_of("cylinders"), "6 values for 5 cylinders");
    expect_bad("strokes", "strokes = 3", "strokes", 0, "must be 2 or 4");
    expect_bad("rod_length_m", "rod_length_m = 0.05", "rod_length_m", 0, "must be longer");
    expect_bad("phase_deg", "phase_deg = 0, 56.5, 120, 176.5, 240", "phase_deg", 0,
               "5 values for 6 cylinders");
    expect_bad("phase_deg", "phase_deg = 0, 56.5, 120, 176.5, 240, 400", "phase_deg", 0,
               "value 6 (400) is outside 0 to 360 degrees");
    expect_bad("phase_deg", "phase_deg = 0, 56.5, x, 176.5, 240, 296.5", "phase_deg", 0,
               "value 3 is not a number");
    expect_bad("labels", "labels = 1L, 3R, 3L, 2R, 2L", "labels", 0, "5 labels for 6");
    expect_bad("labels", "labels = 1L, 3R, 3L, 2R, 2L, 1L", "labels", 0, "label 1L given twice");
    expect_bad("teeth", "teeth = 0", "teeth", 0, "0 is out of range");
    expect_bad("tooth0_deg", "tooth0_deg = 360", "tooth0_deg", 0, "must be below 360");
    expect_bad("pressure_step_deg", "pressure_step_deg = 0.7", "pressure_step_deg", 0,
               "must divide the 360-degree cycle");
    expect_bad("w", "w = -1", "w", 0, "-1 is out of range");
    expect_bad("crank_mode_Hz", "crank_mode_Hz = -5", "crank_mode_Hz", 0, "-5 is out of range");
    expect_bad("crank_mode_Hz", "crank_mode_Hz = fast", "crank_mode_Hz", 0, "not a number");
    expect_bad("rod_inertia_kgm2", "rod_inertia_kgm2 = 50", "inertia_kgm2",
               line_of("inertia_kgm2") - line_of("rod_inertia_kgm2"), "too small");
    expect_bad("mu", "mu = 1.04 1.05", "mu", 0, "not a number");
    expect_bad("friction_Nms", "friction_Nms = 1.24\nfriction_Nms = 2", "friction_Nms", 1,
               "given twice (first on line");
    expect_bad("friction_Nms", "friction_Nms = 1.24\nfrction_Nms = 2", "frction_Nms", 1,
               "unknown key");
    expect_bad("name", "name =", "name", 0, "must have 1 to 127 characters");
    /* a line that is not INI at all */
    {
        char path[] = "/tmp/cm-engine-XXXXXX";
        int fd = mkstemp(path);
        close(fd);
        int at = write_variant(path, "k", "this is not ini");
        nmsg = 0;
        CHECK(cm_engine_load(path, &e) == -1, "a non-INI line is rejected");
        char want[256];
        snprintf(want, sizeof want, "%s:%d: not an INI line", path, at);
        CHECK(strcmp(last, want) == 0, "message '%s', want '%s'", last, want);
        unlink(path);
    }
    nmsg = 0;
    CHECK(cm_engine_load("/nonexistent/engine.ini", &e) == -1 &&
              strstr(last, "/nonexistent/engine.ini: cannot open engine file") == last,
          "a missing engine file: '%s'", last);
    /* a section other tools own is ignored */
    {
        char path[] = "/tmp/cm-engine-XXXXXX";
        int fd = mkstemp(path);
        close(fd);
        write_variant(path, NULL, "[simulator]\nport_open_deg = 120");
        nmsg = 0;
        CHECK(cm_engine_load(path, &e) == 0 && nmsg == 0, "foreign section ignored: '%s'", last);
        unlink(path);
    }
    return check_summary("test_engine");
}
