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

static int check(const char *path, int replaces)
{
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
