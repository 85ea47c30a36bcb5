/* Reader for the peers' reference files in ctests/peers/reference/ (written by run_peers.py):
 * '#' lines are provenance ("# param name = value" among them), every other line is one row of
 * whitespace-separated fields. A file longer than REF_MAX_ROWS rows is marked `truncated`;
 * callers check it. */
#ifndef MAGPILE_PEER_REF_H
#define MAGPILE_PEER_REF_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define REF_MAX_ROWS 4096
#define REF_MAX_COLS 16

typedef struct {
    int rows, found;
    int truncated; /* 1 if the file had more than REF_MAX_ROWS rows (the rest not read) */
    char kind[REF_MAX_ROWS][16];              /* first field of each row */
    double v[REF_MAX_ROWS][REF_MAX_COLS];     /* numeric fields (the first as well if numeric) */
    int cols[REF_MAX_ROWS];
    char version[256];
} peer_ref;

/* Loads dir/name into *r (static storage is the caller's); r->found = 0 if the file is absent. */
static inline void ref_load(peer_ref *r, const char *dir, const char *name) {
    char path[1024], line[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    memset(r, 0, sizeof *r);
    FILE *f = fopen(path, "r");
    if (!f) return;
    r->found = 1;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#') {
            if (strncmp(line, "# version: ", 11) == 0) {
                snprintf(r->version, sizeof r->version, "%.200s", line + 11);
                r->version[strcspn(r->version, "\n")] = 0;
            }
            continue;
        }
        if (r->rows >= REF_MAX_ROWS) {
            r->truncated = 1;
            break;
        }
        int c = 0;
        for (char *tok = strtok(line, " \t\n"); tok && c < REF_MAX_COLS; tok = strtok(NULL, " \t\n")) {
            if (c == 0) snprintf(r->kind[r->rows], sizeof r->kind[0], "%.15s", tok);
            r->v[r->rows][c++] = strtod(tok, NULL);
        }
        if (c > 0) r->cols[r->rows++] = c;
    }
    fclose(f);
}

/* The value of "# param name = value" in dir/name, or NAN. */
static inline double ref_param(const char *dir, const char *file, const char *name) {
    char path[1024], line[4096], key[128];
    snprintf(path, sizeof path, "%s/%s", dir, file);
    snprintf(key, sizeof key, "# param %s = ", name);
    FILE *f = fopen(path, "r");
    double out = NAN;
    if (!f) return out;
    while (fgets(line, sizeof line, f))
        if (strncmp(line, key, strlen(key)) == 0) out = strtod(line + strlen(key), NULL);
    fclose(f);
    return out;
}

#endif
