/* commands.c — parse and run commands. Each command checks its words, builds the new
 * settings on a copy and only then replaces the session's, so a failing command changes
 * nothing. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "console/commands.h"
#include "io/diag.h"
#include "io/lines.h"

#define MAXW 16

struct ctx {
    cm_session *s;
    const char *where;
    long line;
};

typedef int (*cmd_fn)(struct ctx *c, int argc, char **argv);

struct cmd {
    const char *name, *usage, *help;
    cmd_fn fn;
    const char *const *args;
};

static int fail(struct ctx *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int fail(struct ctx *c, const char *fmt, ...)
{
    char m[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m, sizeof m, fmt, ap);
    va_end(ap);
    cm_diag(c->where, c->line, "%s", m);
    return -1;
}

static int number(struct ctx *c, const char *cmd, const char *w, double *v)
{
    char *end;
    errno = 0;
    double d = strtod(w, &end);
    if (!*w || *end || errno || !isfinite(d))
        return fail(c, "%s: '%s' is not a number", cmd, w);
    *v = d;
    return 0;
}

/* Replace the session's settings by ns if they fit the engine. */
static int apply(struct ctx *c, const char *cmd, const cm_settings *ns)
{
    const char *why;
    if (cm_settings_check(&c->s->engine, ns, &why))
        return fail(c, "%s: %s", cmd, why);
    c->s->settings = *ns;
    return 0;
}

static int want(struct ctx *c, int argc, int lo, int hi, const char *usage)
{
    if (argc - 1 < lo || argc - 1 > hi)
        return fail(c, "usage: %s", usage);
    return 0;
}

static const struct cmd cmds[];

static int c_estimator(struct ctx *c, int argc, char **argv)
{
    if (want(c, argc, 1, 2, "estimator sls | ge [normalised|plain] | lsef [discrete|bounded]"))
        return -1;
    cm_settings ns = c->s->settings;
    int est = cm_est_parse(argv[1]);
    if (est < 0)
        return fail(c, "estimator: '%s' is not sls, ge or lsef", argv[1]);
    ns.ident.estimator = est;
    if (argc == 3) {
        const char *v = argv[2];
        if (est == CM_EST_GE && (strcmp(v, "normalised") == 0 || strcmp(v, "plain") == 0))
            ns.ident.ge_plain = strcmp(v, "plain") == 0;
        else if (est == CM_EST_LSEF && (strcmp(v, "discrete") == 0 || strcmp(v, "bounded") == 0))
            ns.ident.lsef_bounded = strcmp(v, "bounded") == 0;
        else
            return fail(c, "estimator: %s has no form '%s'", argv[1], v);
    }
    return apply(c, "estimator", &ns);
}

static int c_lambda(struct ctx *c, int argc, char **argv)
{
    cm_settings ns = c->s->settings;
    if (want(c, argc, 1, 1, "lambda X (forgetting factor, 0 < X <= 1)") ||
        number(c, "lambda", argv[1], &ns.ident.lambda))
        return -1;
    return apply(c, "lambda", &ns);
}

static int c_gain(struct ctx *c, int argc, char **argv)
{
    cm_settings ns = c->s->settings;
    if (want(c, argc, 1, 1, "gain X (gradient estimator)") ||
        number(c, "gain", argv[1], &ns.ident.gain))
        return -1;
    return apply(c, "gain", &ns);
}

static int c_average(struct ctx *c, int argc, char **argv)
{
    cm_settings ns = c->s->settings;
    double v;
    if (want(c, argc, 1, 1, "average N (cycles per window)") || number(c, "average", argv[1], &v))
        return -1;
    if (v != floor(v) || v < 1 || v > 100000)
        return fail(c, "average: %s is not a whole number of cycles from 1 to 100000", argv[1]);
    ns.average = (int)v;
    return apply(c, "average", &ns);
}

static int c_orders(struct ctx *c, int argc, char **argv)
{
    cm_settings ns = c->s->settings;
    if (want(c, argc, 1, 1, "orders X (cut-off of the speed derivative, engine orders)") ||
        number(c, "orders", argv[1], &ns.deriv_orders))
        return -1;
    return apply(c, "orders", &ns);
}

static int c_form(struct ctx *c, int argc, char **argv)
{
    cm_settings ns = c->s->settings;
    if (want(c, argc, 1, 1, "form speed|energy|torque"))
        return -1;
    if (strcmp(argv[1], "speed") == 0)
        ns.ident.form = CM_FORM_SPEED;
    else if (strcmp(argv[1], "energy") == 0)
        ns.ident.form = CM_FORM_ENERGY;
    else if (strcmp(argv[1], "torque") == 0)
        ns.ident.form = CM_FORM_TORQUE;
    else
        return fail(c, "form: '%s' is not speed, energy or torque", argv[1]);
    return apply(c, "form", &ns);
}

static void show_params(cm_session *s)
{
    const cm_settings *st = &s->settings;
    const cm_ident_settings *id = &st->ident;
    cm_say(s, "estimator  %s%s", cm_est_name(id->estimator),
           id->estimator == CM_EST_GE     ? (id->ge_plain ? " plain" : " normalised")
           : id->estimator == CM_EST_LSEF ? (id->lsef_bounded ? " bounded" : " discrete")
                                          : "");
    cm_say(s, "lambda     %g (memory %.0f samples)", id->lambda,
           id->lambda < 1 ? 1 / (1 - id->lambda) : INFINITY);
    cm_say(s, "gain       %g", id->gain);
    cm_say(s, "form       %s", cm_form_name(id->form));
    cm_say(s, "orders     %g (derivative cut-off, engine orders)", st->deriv_orders);
    cm_say(s, "average    %d cycles", st->average);
}

static void show_engine(cm_session *s)
{
    const cm_engine *e = &s->engine;
    cm_say(s, "engine     %s (%s)", e->name, s->engine_path);
    cm_say(s, "cylinders  %d, %d-stroke, cycle %g deg", e->ncyl, e->strokes, 180.0 * e->strokes);
    cm_say(s, "J_E        %.4f kg m^2   b %.3f N m s", e->je, e->b);
    cm_say(s, "teeth      %d, tooth 0 at %.2f deg", e->teeth, e->tooth0 * 180 / M_PI);
    for (int i = 0; i < e->ncyl; i++)
        cm_say(s, "  %d %-4s   phase %6.1f deg", i + 1, e->label[i], e->phase[i] * 180 / M_PI);
}

static int c_show(struct ctx *c, int argc, char **argv)
{
    if (want(c, argc, 0, 1, "show [params|engine]"))
        return -1;
    if (argc == 1 || strcmp(argv[1], "params") == 0)
        show_params(c->s);
    else if (strcmp(argv[1], "engine") == 0)
        show_engine(c->s);
    else
        return fail(c, "show: '%s' is not params or engine", argv[1]);
    return 0;
}

static int c_report(struct ctx *c, int argc, char **argv)
{
    (void)argv;
    if (want(c, argc, 0, 0, "report"))
        return -1;
    return cm_report(c->s, c->where, c->line);
}

static int c_source(struct ctx *c, int argc, char **argv)
{
    if (want(c, argc, 1, 1, "source FILE"))
        return -1;
    if (c->s->source_depth >= 8)
        return fail(c, "source: files nested more than 8 deep");
    return cm_cmd_file(c->s, argv[1]);
}

static int c_quit(struct ctx *c, int argc, char **argv)
{
    (void)argv;
    if (want(c, argc, 0, 0, "quit"))
        return -1;
    c->s->quit = 1;
    return 0;
}

static int c_help(struct ctx *c, int argc, char **argv);

static const char *const est_args[] = {"sls", "ge", "lsef", NULL};
static const char *const show_args[] = {"params", "engine", NULL};
static const char *const form_args[] = {"speed", "energy", "torque", NULL};

static const struct cmd cmds[] = {
    {"estimator", "estimator sls | ge [normalised|plain] | lsef [discrete|bounded]",
     "identification method, from the next cycle", c_estimator, est_args},
    {"lambda", "lambda X", "forgetting factor of lsef, 0 < X <= 1 (memory 1/(1-X) samples)",
     c_lambda, NULL},
    {"gain", "gain X", "gain of the gradient estimator (normalised: 0 < X < 2)", c_gain, NULL},
    {"average", "average N", "cycles per window: one result per N cycles", c_average, NULL},
    {"orders", "orders X", "cut-off of the speed derivative, in engine orders", c_orders, NULL},
    {"form", "form speed|energy|torque", "regression of the identification", c_form,
     form_args},
    {"show", "show [params|engine]", "the settings, or the engine description", c_show,
     show_args},
    {"report", "report", "thesis tables 4.1-4.3 for the recording, all three estimators",
     c_report, NULL},
    {"source", "source FILE", "run the commands in FILE", c_source, NULL},
    {"help", "help [COMMAND]", "list the commands, or explain one", c_help, NULL},
    {"quit", "quit", "leave crankmon", c_quit, NULL},
};
#define NCMD (sizeof cmds / sizeof cmds[0])

static int c_help(struct ctx *c, int argc, char **argv)
{
    if (want(c, argc, 0, 1, "help [COMMAND]"))
        return -1;
    for (size_t i = 0; i < NCMD; i++)
        if (argc == 1 || strcmp(argv[1], cmds[i].name) == 0) {
            cm_say(c->s, "%-64s %s", cmds[i].usage, cmds[i].help);
            if (argc == 2)
                return 0;
        }
    if (argc == 2)
        return fail(c, "help: no command '%s'", argv[1]);
    return 0;
}

const char *const *cm_cmd_names(void)
{
    static const char *names[NCMD + 1];
    for (size_t i = 0; i < NCMD; i++)
        names[i] = cmds[i].name;
    return names;
}

const char *const *cm_cmd_args(const char *command)
{
    for (size_t i = 0; i < NCMD; i++)
        if (strcmp(cmds[i].name, command) == 0)
            return cmds[i].args;
    return NULL;
}

/* Split into words: blanks separate, "..." groups, # starts a comment. -1 when unbalanced
 * or too many words. */
static int split(char *buf, char **w, int max)
{
    int n = 0;
    char *p = buf;
    for (;;) {
        while (*p == ' ' || *p == '\t')
            p++;
        if (!*p || *p == '#')
            return n;
        if (n == max)
            return -1;
        if (*p == '"') {
            char *q = strchr(p + 1, '"');
            if (!q)
                return -1;
            *q = '\0';
            w[n++] = p + 1;
            p = q + 1;
            continue;
        }
        w[n++] = p;
        while (*p && *p != ' ' && *p != '\t')
            p++;
        if (*p)
            *p++ = '\0';
    }
}

int cm_cmd_exec(cm_session *s, const char *text, const char *where, long line)
{
    struct ctx c = {s, where, line};
    char buf[CM_LINE_MAX + 1];
    if (strlen(text) > CM_LINE_MAX)
        return fail(&c, "command longer than %d characters", CM_LINE_MAX);
    snprintf(buf, sizeof buf, "%s", text);
    size_t n = strlen(buf);
    while (n > 0 && (buf[n - 1] == '\n' || buf[n - 1] == '\r'))
        buf[--n] = '\0';
    char *w[MAXW];
    int argc = split(buf, w, MAXW);
    if (argc < 0)
        return fail(&c, "unbalanced quote or too many words");
    if (argc == 0)
        return 0;
    for (size_t i = 0; i < NCMD; i++)
        if (strcmp(w[0], cmds[i].name) == 0)
            return cmds[i].fn(&c, argc, w);
    return fail(&c, "unknown command '%s' (try 'help')", w[0]);
}

int cm_cmd_file(cm_session *s, const char *path)
{
    FILE *fp = fopen(path, "r");
    if (!fp) {
        cm_diag(path, 0, "cannot read commands: %s", strerror(errno));
        return -1;
    }
    char line[CM_LINE_MAX + 2];
    long ln = 0;
    int rc = 0;
    s->source_depth++;
    while (rc == 0 && !s->quit && fgets(line, sizeof line, fp)) {
        ln++;
        if (!strchr(line, '\n') && !feof(fp)) {
            cm_diag(path, ln, "command longer than %d characters", CM_LINE_MAX);
            rc = -1;
            break;
        }
        rc = cm_cmd_exec(s, line, path, ln);
    }
    s->source_depth--;
    fclose(fp);
    return rc;
}
