/* Flag parsing, exit codes and progress for snowtool. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <omp.h>

#include "cli.h"

/* Order matters: common_target() maps them by index. */
static const cli_flag common_flags[] = {
    {"--quiet", CLI_SWITCH, NULL, 0, 0, NULL, "print nothing but errors"},
    {"--threads", CLI_INT, NULL, 1, 1024, "N", "OpenMP threads (default: all cores)"},
    {"--help", CLI_SWITCH, NULL, 0, 0, NULL, "show this help"},
    {"-o", CLI_STRING, NULL, 0, 0, "OUT", "the output, instead of the last positional argument"},
    {"--output", CLI_STRING, NULL, 0, 0, "OUT", "same as -o"},
};
enum { COMMON_FLAG_COUNT = sizeof common_flags / sizeof common_flags[0], COMMON_OUTPUT = 3 };

static void *common_target(const cli_flag *f, cli_common *common)
{
    switch (f - common_flags) {
    case 0: return &common->quiet;
    case 1: return &common->threads;
    case 2: return &common->help;
    default: return (void *)&common->output;
    }
}

static int parse_int(const char *cmd, const cli_flag *f, const char *text, int *out)
{
    char *end;
    errno = 0;
    long long v = strtoll(text, &end, 10);
    if (end == text || *end != '\0' || errno == ERANGE) {
        fprintf(stderr, "snowtool %s: %s '%s' is not an integer (allowed %.0f..%.0f)\n", cmd, f->name,
                text, f->min, f->max);
        return EXIT_USAGE;
    }
    if ((double)v < f->min || (double)v > f->max) {
        fprintf(stderr, "snowtool %s: %s %lld is outside the allowed range %.0f..%.0f\n", cmd, f->name, v,
                f->min, f->max);
        return EXIT_USAGE;
    }
    *out = (int)v;
    return EXIT_OK;
}

static int parse_seed(const char *cmd, const cli_flag *f, const char *text, uint64_t *out)
{
    char *end;
    errno = 0;
    /* strtoull would wrap a minus sign around; a seed has none. */
    unsigned long long v = text[0] == '-' ? 0 : strtoull(text, &end, 10);
    /* Up to 2^63 - 1: the file's history keeps integers as int64, so every
     * seed given here reads back as itself. */
    if (text[0] == '-' || end == text || *end != '\0' || errno == ERANGE || v > (unsigned long long)INT64_MAX) {
        fprintf(stderr, "snowtool %s: %s '%s' is not an integer in the allowed range 0..%lld\n", cmd, f->name, text,
                (long long)INT64_MAX);
        return EXIT_USAGE;
    }
    *out = (uint64_t)v;
    return EXIT_OK;
}

static int parse_double_text(const char *text, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(text, &end);
    if (end == text || *end != '\0' || errno == ERANGE || !isfinite(v)) return 0;
    *out = v;
    return 1;
}

static int parse_double(const char *cmd, const cli_flag *f, const char *text, double *out)
{
    double v;
    if (!parse_double_text(text, &v)) {
        fprintf(stderr, "snowtool %s: %s '%s' is not a finite number (allowed %g..%g)\n", cmd, f->name, text,
                f->min, f->max);
        return EXIT_USAGE;
    }
    if (v < f->min || v > f->max) {
        fprintf(stderr, "snowtool %s: %s %g is outside the allowed range %g..%g\n", cmd, f->name, v, f->min,
                f->max);
        return EXIT_USAGE;
    }
    *out = v;
    return EXIT_OK;
}

static int parse_vec3(const char *cmd, const cli_flag *f, const char *text, double out[3])
{
    double v[3];
    if (!cli_parse_list(text, 3, v)) {
        fprintf(stderr, "snowtool %s: %s '%s' must be three finite numbers x,y,z\n", cmd, f->name, text);
        return EXIT_USAGE;
    }
    for (int k = 0; k < 3; ++k)
        if (v[k] < f->min || v[k] > f->max) {
            fprintf(stderr, "snowtool %s: %s component %g is outside the allowed range %g..%g\n", cmd, f->name,
                    v[k], f->min, f->max);
            return EXIT_USAGE;
        }
    memcpy(out, v, sizeof v);
    return EXIT_OK;
}

static const cli_flag *find_flag(const cli_command *cmd, const char *name, size_t len)
{
    for (int i = 0; i < cmd->flag_count; ++i)
        if (strlen(cmd->flags[i].name) == len && strncmp(cmd->flags[i].name, name, len) == 0) return &cmd->flags[i];
    for (int i = 0; i < COMMON_FLAG_COUNT; ++i)
        if (strlen(common_flags[i].name) == len && strncmp(common_flags[i].name, name, len) == 0 &&
            !(cmd->no_output && i >= COMMON_OUTPUT))
            return &common_flags[i];
    return NULL;
}

static int apply(const char *cmd, const cli_flag *f, void *target, const char *value)
{
    switch (f->kind) {
    case CLI_INT: return parse_int(cmd, f, value, target);
    case CLI_DOUBLE: return parse_double(cmd, f, value, target);
    case CLI_VEC3: return parse_vec3(cmd, f, value, target);
    case CLI_SEED: return parse_seed(cmd, f, value, target);
    case CLI_STRING: *(const char **)target = value; return EXIT_OK;
    case CLI_SWITCH: *(int *)target = 1; return EXIT_OK;
    }
    return EXIT_USAGE;
}

/* The parameter row a flag "--[no-]PREFIXname-with-dashes" names. */
typedef struct param_flag {
    const cli_params *set;
    snow_param_info info;
    int negated; /* --no-NAME of a BOOL */
} param_flag;

static int skipped(const cli_params *set, const char *field)
{
    if (set->skip == NULL) return 0;
    size_t n = strlen(field);
    for (const char *p = strstr(set->skip, field); p != NULL; p = strstr(p + 1, field))
        if ((p == set->skip || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return 1;
    return 0;
}

/* "--t-sun" of field "t_sun" under prefix. */
static void flag_name(const cli_params *set, const char *field, int negated, char *out, size_t size)
{
    snprintf(out, size, "--%s%s%s", negated ? "no-" : "", set->prefix ? set->prefix : "", field);
    for (char *c = out + 2; *c; ++c)
        if (*c == '_') *c = '-';
}

static int find_param(const cli_command *cmd, const char *arg, size_t len, param_flag *out)
{
    char name[96];
    for (int s = 0; s < cmd->params_count; ++s) {
        const cli_params *set = &cmd->params[s];
        for (int i = 0; i < set->count(); ++i) {
            snow_param_info info;
            if (set->get(i, &info) != SNOW_OK || skipped(set, info.name)) continue;
            for (int negated = 0; negated <= (info.type == SNOW_PARAM_BOOL); ++negated) {
                flag_name(set, info.name, negated, name, sizeof name);
                if (strlen(name) == len && strncmp(name, arg, len) == 0) {
                    out->set = set;
                    out->info = info;
                    out->negated = negated;
                    return 1;
                }
            }
        }
    }
    return 0;
}

static int apply_param(const char *cmd, const param_flag *pf, const char *flag, const char *value)
{
    const char *text = pf->info.type == SNOW_PARAM_BOOL ? (pf->negated ? "false" : "true") : value;
    if (snow_param_set_text(&pf->info, pf->set->def, text) != SNOW_OK) {
        fprintf(stderr, "snowtool %s: %s: %s\n", cmd, flag, snow_last_error());
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

/* The last --preset NAME before "--", applied to its def first. */
static int apply_preset(const cli_command *cmd, int argc, char **argv)
{
    const char *found = NULL;
    for (int i = 0; i < argc && strcmp(argv[i], "--") != 0; ++i) {
        if (strcmp(argv[i], "--preset") == 0 && i + 1 < argc) found = argv[++i];
        else if (strncmp(argv[i], "--preset=", 9) == 0) found = argv[i] + 9;
    }
    if (found == NULL) return EXIT_OK;
    if (cmd->preset->apply(cmd->preset->def, found) != SNOW_OK) {
        fprintf(stderr, "snowtool %s: --preset: %s\n", cmd->name, snow_last_error());
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

/* The value of argv[*i]: after '=' (eq), or the next argument (*i moves
 * on); a switch takes none. */
static int flag_value(const char *cmd, const char *flag, int is_switch, const char *eq, int argc, char **argv,
                      int *i, const char **value)
{
    *value = NULL;
    if (is_switch) {
        if (eq == NULL) return EXIT_OK;
        fprintf(stderr, "snowtool %s: %s takes no value\n", cmd, flag);
        return EXIT_USAGE;
    }
    if (eq != NULL) *value = eq + 1;
    else if (*i + 1 < argc) *value = argv[++*i];
    else {
        fprintf(stderr, "snowtool %s: %s needs a value\n", cmd, flag);
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

int cli_parse(const cli_command *cmd, int argc, char **argv, cli_common *common)
{
    memset(common, 0, sizeof *common);
    if (cmd->preset != NULL) {
        int rc = apply_preset(cmd, argc, argv);
        if (rc != EXIT_OK) return rc;
    }
    int only_positional = 0;
    for (int i = 0; i < argc; ++i) {
        const char *arg = argv[i];
        if (only_positional || arg[0] != '-' || strcmp(arg, "-") == 0) {
            if (common->positional_count >= cmd->positional_max) {
                fprintf(stderr, "snowtool %s: unexpected argument '%s' (usage: snowtool %s %s)\n", cmd->name, arg,
                        cmd->name, cmd->usage);
                return EXIT_USAGE;
            }
            common->positional[common->positional_count++] = arg;
            continue;
        }
        if (strcmp(arg, "--") == 0) {
            only_positional = 1;
            continue;
        }
        const char *eq = strchr(arg, '=');
        size_t len = eq ? (size_t)(eq - arg) : strlen(arg);
        if (cmd->preset != NULL && len == 8 && strncmp(arg, "--preset", 8) == 0) {
            if (eq == NULL) ++i; /* applied already (apply_preset) */
            continue;
        }
        param_flag pf;
        if (find_param(cmd, arg, len, &pf)) {
            char flag[96];
            snprintf(flag, sizeof flag, "%.*s", (int)len, arg);
            const char *value = NULL;
            int rc = flag_value(cmd->name, flag, pf.info.type == SNOW_PARAM_BOOL, eq, argc, argv, &i, &value);
            if (rc == EXIT_OK) rc = apply_param(cmd->name, &pf, flag, value);
            if (rc != EXIT_OK) return rc;
            continue;
        }
        const cli_flag *f = find_flag(cmd, arg, len);
        if (f == NULL) {
            fprintf(stderr, "snowtool %s: unknown flag '%.*s' (see snowtool %s --help)\n", cmd->name, (int)len, arg,
                    cmd->name);
            return EXIT_USAGE;
        }
        void *target = f >= common_flags && f < common_flags + COMMON_FLAG_COUNT ? common_target(f, common) : f->target;
        const char *value = NULL;
        int rc = flag_value(cmd->name, f->name, f->kind == CLI_SWITCH, eq, argc, argv, &i, &value);
        if (rc == EXIT_OK) rc = apply(cmd->name, f, target, value);
        if (rc != EXIT_OK) return rc;
    }
    if (common->help) {
        cli_print_help(cmd);
        return EXIT_OK;
    }
    /* -o OUT is the last positional argument given another way
     * (docs/conventions.md): both forms, never both at once. */
    if (common->output != NULL) {
        if (common->positional_count >= cmd->positional_max) {
            fprintf(stderr, "snowtool %s: the output is given twice, as an argument and as -o %s (usage: snowtool %s %s)\n",
                    cmd->name, common->output, cmd->name, cmd->usage);
            return EXIT_USAGE;
        }
        common->positional[common->positional_count++] = common->output;
    }
    if (common->positional_count < cmd->positional_min) {
        fprintf(stderr, "snowtool %s: missing arguments (usage: snowtool %s %s)\n", cmd->name, cmd->name, cmd->usage);
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

static void print_flag(const cli_flag *f)
{
    char left[64];
    snprintf(left, sizeof left, "%s%s%s", f->name, f->metavar ? " " : "", f->metavar ? f->metavar : "");
    printf("  %-26s %s", left, f->help);
    if (f->kind == CLI_INT && f->target != NULL)
        printf(" (default %d; %.0f..%.0f)", *(const int *)f->target, f->min, f->max);
    else if (f->kind == CLI_DOUBLE && f->target != NULL)
        printf(" (default %g; %g..%g)", *(const double *)f->target, f->min, f->max);
    else if (f->kind == CLI_SEED && f->target != NULL)
        printf(" (default %llu; 0..%lld)", (unsigned long long)*(const uint64_t *)f->target, (long long)INT64_MAX);
    else if (f->kind == CLI_VEC3 && f->target != NULL) {
        const double *v = f->target;
        printf(" (default %g,%g,%g)", v[0], v[1], v[2]);
    } else if (f->kind == CLI_STRING && f->target != NULL && *(const char *const *)f->target != NULL)
        printf(" (default %s)", *(const char *const *)f->target);
    printf("\n");
}

static const char *metavar(const snow_param_info *p)
{
    switch (p->type) {
    case SNOW_PARAM_INT: case SNOW_PARAM_INT64: case SNOW_PARAM_SEED: return "N";
    case SNOW_PARAM_DOUBLE: return "X";
    case SNOW_PARAM_VEC3: return "X,Y,Z";
    case SNOW_PARAM_CHOICE: return "NAME";
    case SNOW_PARAM_STRING: return "TEXT";
    case SNOW_PARAM_BOOL: break;
    }
    return NULL;
}

/* One line per parameter: the table's help, unit, default and range. */
static void print_params(const cli_params *set)
{
    for (int i = 0; i < set->count(); ++i) {
        snow_param_info p;
        if (set->get(i, &p) != SNOW_OK || skipped(set, p.name)) continue;
        char name[96], left[128], value[128], range[160];
        flag_name(set, p.name, 0, name, sizeof name);
        if (p.type == SNOW_PARAM_BOOL) snprintf(left, sizeof left, "--[no-]%s", name + 2);
        else snprintf(left, sizeof left, "%s %s", name, metavar(&p));
        snow_param_format_value(&p, set->def, value, sizeof value);
        snow_param_format_range(&p, range, sizeof range);
        printf("  %-26s %s%s%s (default %s; %s)\n", left, p.help, p.unit[0] ? ", " : "", p.unit, value, range);
    }
}

void cli_print_help(const cli_command *cmd)
{
    printf("usage: snowtool %s %s\n\n%s\n\nflags:\n", cmd->name, cmd->usage, cmd->summary);
    if (cmd->preset != NULL) {
        printf("  %-26s applied first, wherever it stands:", "--preset NAME");
        for (int i = 0; i < cmd->preset->count(); ++i) printf("%s %s", i ? "," : "", cmd->preset->name(i));
        printf("\n");
    }
    for (int i = 0; i < cmd->params_count; ++i) print_params(&cmd->params[i]);
    for (int i = 0; i < cmd->flag_count; ++i) print_flag(&cmd->flags[i]);
    for (int i = 0; i < (cmd->no_output ? COMMON_OUTPUT : COMMON_FLAG_COUNT); ++i) print_flag(&common_flags[i]);
    printf("\nexit codes: 0 success, 1 runtime failure, 2 usage error, 3 bad input file\n");
}

int cli_exit_code(snow_status status)
{
    switch (status) {
    case SNOW_OK: return EXIT_OK;
    case SNOW_ERR_ARGUMENT: case SNOW_ERR_UNSTABLE: case SNOW_ERR_DEF: return EXIT_USAGE;
    case SNOW_ERR_IO: case SNOW_ERR_FORMAT: case SNOW_ERR_LIMIT: return EXIT_BAD_INPUT;
    default: return EXIT_RUNTIME;
    }
}

/* The library's message, less a leading "<cmd>: " that would repeat ours. */
static const char *stage_message(const char *cmd)
{
    const char *msg = snow_last_error();
    size_t n = strlen(cmd);
    return strncmp(msg, cmd, n) == 0 && msg[n] == ':' && msg[n + 1] == ' ' ? msg + n + 2 : msg;
}

int cli_report(const char *cmd, snow_status status)
{
    fprintf(stderr, "snowtool %s: %s\n", cmd, stage_message(cmd));
    return cli_exit_code(status);
}

int cli_load(const char *cmd, const char *path, snow_grid **out)
{
    snow_status rc = snow_grid_load_contained(path, NULL, NULL, out); /* docs/security.md */
    if (rc == SNOW_OK) return EXIT_OK;
    fprintf(stderr, "snowtool %s: %s\n", cmd, snow_last_error());
    return rc == SNOW_ERR_NOMEM ? EXIT_RUNTIME : EXIT_BAD_INPUT;
}

/* An output that cannot be written is a usage error (exit 2). */
static int output_verdict(const char *cmd, snow_status rc)
{
    if (rc == SNOW_OK) return EXIT_OK;
    fprintf(stderr, "snowtool %s: %s\n", cmd, snow_last_error());
    return EXIT_USAGE;
}

int cli_check_output(const char *cmd, const char *path)
{
    return output_verdict(cmd, snow_check_output_path(path));
}

int cli_check_output_for(const char *cmd, const char *path, const char *input)
{
    return output_verdict(cmd, snow_check_output_for_input(path, input));
}

int cli_prepare_dir(const char *cmd, const char *flag, const char *dir)
{
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "snowtool %s: %s %s: cannot create the folder (%s)\n", cmd, flag, dir, strerror(errno));
        return EXIT_USAGE;
    }
    struct stat st;
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
        fprintf(stderr, "snowtool %s: %s %s is not a folder\n", cmd, flag, dir);
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

double cli_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void cli_progress_init(cli_progress *p, const cli_common *common)
{
    p->enabled = !common->quiet;
    p->terminal = isatty(STDERR_FILENO);
    p->started = cli_now();
    p->last_print = 0.0;
    p->stage[0] = '\0';
    p->tenths = 0;
}

/* On a terminal one line rewritten at most 5 times a second; elsewhere (a
 * pipe, a log file, CI) one full line at every tenth of a stage. */
static int progress_print(void *user, const char *stage, int64_t done, int64_t total)
{
    cli_progress *p = user;
    if (!p->enabled || total <= 0) return 0;
    double now = cli_now();
    if (strncmp(p->stage, stage, sizeof p->stage - 1) != 0) {
        if (p->terminal && p->last_print > 0.0) fprintf(stderr, "\n");
        if (p->stage[0] != '\0') p->started = now; /* a later stage of the same run */
        snprintf(p->stage, sizeof p->stage, "%s", stage);
        p->last_print = 0.0;
        p->tenths = 0;
    }
    int tenths = (int)(10 * done / total);
    if (p->terminal ? now - p->last_print < 0.2 && done < total : tenths <= p->tenths) return 0;
    p->last_print = now;
    p->tenths = tenths;
    double elapsed = now - p->started;
    double rate = elapsed > 0 ? (double)done / elapsed : 0.0;
    double eta = rate > 0 ? (double)(total - done) / rate : 0.0;
    if (p->terminal)
        fprintf(stderr, "\r%s: %lld/%lld (%.1f/s, ETA %.0f s)   ", stage, (long long)done, (long long)total, rate, eta);
    else
        fprintf(stderr, "%s: %3d%% %lld/%lld (%.1f s, ETA %.0f s)\n", stage, 10 * tenths, (long long)done,
                (long long)total, elapsed, eta);
    fflush(stderr);
    return 0;
}

snow_progress cli_progress_hook(cli_progress *p)
{
    snow_progress hook = {progress_print, p};
    return hook;
}

void cli_progress_done(cli_progress *p)
{
    if (p->enabled && p->terminal && p->last_print > 0.0) fprintf(stderr, "\n");
}

void cli_apply_threads(const cli_common *common)
{
    if (common->threads > 0) omp_set_num_threads(common->threads);
}
