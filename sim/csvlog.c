/* csvlog.c: see csvlog.h. */
#include "csvlog.h"

#include <errno.h>

static void failed(csvlog *log)
{
    if (!log->failed) {
        log->failed = true;
        log->error = errno;
    }
}

bool csvlog_open(csvlog *log, const char *path)
{
    log->failed = false;
    log->error = 0;
    log->file = fopen(path, "w");
    if (log->file == NULL) {
        return false;
    }
    if (fprintf(log->file, "cycle,t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6,x,y,z,pos_err,"
                           "ori_err,fx,fy,fz,tx,ty,tz,cfx,cfy,cfz,depth,exec_ns,exec_cycles,"
                           "regions,limited,status,scale\n") < 0) {
        failed(log);
    }
    return true;
}

void csvlog_row(csvlog *log, uint32_t cycle, double t, const real_t q[6],
                const lsvd_controller_status *s, const real_t force[6], const contact_result *touch,
                double exec_ns, uint64_t exec_cycles, int code)
{
    int i;
    if (log->file == NULL || log->failed) {
        return; /* after a failure (a full disk): the run goes on, the summary reports it */
    }
    if (fprintf(log->file, "%u,%.9f", (unsigned)cycle, t) < 0) {
        failed(log);
    }
    for (i = 0; i < 6; ++i) {
        fprintf(log->file, ",%.9g", (double)q[i]);
    }
    for (i = 0; i < 6; ++i) {
        fprintf(log->file, ",%.9g", (double)s->qdot[i]);
    }
    fprintf(log->file, ",%.9g,%.9g,%.9g,%.9g,%.9g", (double)s->position[0], (double)s->position[1],
            (double)s->position[2], (double)s->pos_err, (double)s->ori_err);
    for (i = 0; i < 6; ++i) {
        fprintf(log->file, ",%.9g", (double)force[i]);
    }
    if (fprintf(log->file, ",%.17g,%.17g,%.17g,%.17g,%.0f,%llu,%d,%u,%d,%.6g\n", touch->force[0],
                touch->force[1], touch->force[2], touch->depth, exec_ns,
                (unsigned long long)exec_cycles, s->regions, (unsigned)s->limited, code,
                (double)s->scale) < 0) {
        failed(log);
    }
}

bool csvlog_close(csvlog *log)
{
    if (log->file != NULL) {
        if (fflush(log->file) != 0) {
            failed(log);
        }
        if (fclose(log->file) != 0) {
            failed(log);
        }
        log->file = NULL;
    }
    return !log->failed;
}
