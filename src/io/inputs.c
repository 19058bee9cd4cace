/* inputs.c — the run's input files, by device and inode. */
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "diag.h"
#include "inputs.h"

#define MAX_INPUTS 64

static struct {
    dev_t dev;
    ino_t ino;
    int whole;      /* read whole and closed at load (a state file): may be replaced */
    char path[256]; /* for the message (may be cut) */
} g_in[MAX_INPUTS];
static int g_n;

static void add(const char *path, int whole)
{
    struct stat st;
    if (!path || strcmp(path, "-") == 0 || stat(path, &st) || !S_ISREG(st.st_mode))
        return;
    for (int i = 0; i < g_n; i++)
        if (g_in[i].dev == st.st_dev && g_in[i].ino == st.st_ino) {
            g_in[i].whole &= whole; /* read another way too: an input like any other */
            return;
        }
    if (g_n == MAX_INPUTS)
        return;
    g_in[g_n].dev = st.st_dev;
    g_in[g_n].ino = st.st_ino;
    g_in[g_n].whole = whole;
    snprintf(g_in[g_n].path, sizeof g_in[g_n].path, "%s", path);
    g_n++;
}

void cm_input_add(const char *path)
{
    add(path, 0);
}

void cm_input_add_whole(const char *path)
{
    add(path, 1);
}

void cm_input_add_recording(const char *dir)
{
    if (!dir || strcmp(dir, "-") == 0)
        return;
    char p[4200];
    snprintf(p, sizeof p, "%s/speed.csv", dir);
    cm_input_add(p);
    snprintf(p, sizeof p, "%s/pressure.csv", dir);
    cm_input_add(p);
}

/* The outputs open now (results, events, an export, a file being saved), by name: the
 * directory (device and inode) and the name in it, so that a file not yet made, or made
 * by a rename, is still the same; and by the file itself where it is there. */
struct out {
    dev_t ddev, fdev;
    ino_t dino, fino;
    int has_file;
    char base[256];
    char path[256]; /* for the message (may be cut) */
};
#define MAX_OUTPUTS 16
static struct out g_out[MAX_OUTPUTS];
static int g_nout;

/* 0 with PATH's name (and file) in *o; -1 for what may be written by many (standard output,
 * a device, a pipe) or cannot be looked at */
static int out_name(const char *path, struct out *o)
{
    struct stat st;
    if (!path || strcmp(path, "-") == 0)
        return -1;
    o->has_file = stat(path, &st) == 0;
    if (o->has_file && !S_ISREG(st.st_mode))
        return -1;
    o->fdev = o->has_file ? st.st_dev : 0;
    o->fino = o->has_file ? st.st_ino : 0;
    const char *sl = strrchr(path, '/');
    const char *base = sl ? sl + 1 : path;
    char dir[4096];
    if (sl)
        snprintf(dir, sizeof dir, "%.*s", sl == path ? 1 : (int)(sl - path), path);
    else
        snprintf(dir, sizeof dir, ".");
    if (strlen(base) >= sizeof o->base || stat(dir, &st))
        return -1;
    o->ddev = st.st_dev;
    o->dino = st.st_ino;
    snprintf(o->base, sizeof o->base, "%s", base);
    snprintf(o->path, sizeof o->path, "%s", path);
    return 0;
}

/* the output open now that PATH names, or -1 */
static int out_find(const char *path)
{
    struct out t;
    if (out_name(path, &t))
        return -1;
    for (int i = 0; i < g_nout; i++) {
        const struct out *o = &g_out[i];
        if ((o->ddev == t.ddev && o->dino == t.dino && strcmp(o->base, t.base) == 0) ||
            (o->has_file && t.has_file && o->fdev == t.fdev && o->fino == t.fino))
            return i;
    }
    return -1;
}

void cm_output_hold(const char *path)
{
    if (g_nout < MAX_OUTPUTS && out_find(path) < 0 && out_name(path, &g_out[g_nout]) == 0)
        g_nout++;
}

void cm_output_drop(const char *path)
{
    int i = out_find(path);
    if (i >= 0)
        g_out[i] = g_out[--g_nout];
}

static int check(const char *path, int replaces)
{
    int o = out_find(path);
    if (o >= 0) {
        cm_diag(path, 0, "is already an output of this run (%s): not written twice", g_out[o].path);
        return -1;
    }
    struct stat st;
    if (!path || strcmp(path, "-") == 0 || stat(path, &st) || !S_ISREG(st.st_mode))
        return 0;
    for (int i = 0; i < g_n; i++)
        if (g_in[i].dev == st.st_dev && g_in[i].ino == st.st_ino && !(replaces && g_in[i].whole)) {
            cm_diag(path, 0, "is an input of this run (%s): not written", g_in[i].path);
            return -1;
        }
    return 0;
}

int cm_output_check(const char *path)
{
    return check(path, 0);
}

int cm_output_check_replace(const char *path)
{
    return check(path, 1);
}
