#include "conn_alist.h"

#include <string.h>
#include "memory.h"

#define NARR 10

static uint32_t **arrays(ml_alist *s, uint32_t **out)
{
    out[0] = s->l; out[1] = s->r; out[2] = s->p; out[3] = s->sz; out[4] = s->nx;
    out[5] = s->pv; out[6] = s->vtx; out[7] = s->fr; out[8] = s->aux; out[9] = s->lid;
    return out;
}

static int grow(ml_alist *s, uint32_t cap)
{
    uint32_t *old[NARR], *fresh[NARR];
    int i, n = s->with_aux ? NARR : NARR - 2;
    if (cap < 16) cap = 16;
    arrays(s, old);
    for (i = 0; i < NARR; i++) fresh[i] = NULL;
    for (i = 0; i < n; i++) {
        fresh[i] = (uint32_t *)ml_alloc_array(s->a, cap, sizeof(uint32_t));
        if (!fresh[i]) {
            while (i-- > 0) ml_free(s->a, fresh[i]);
            return 0;
        }
    }
    for (i = 0; i < n; i++) {
        if (s->count) memcpy(fresh[i], old[i], (size_t)s->count * sizeof(uint32_t));
        ml_free(s->a, old[i]);
    }
    s->l = fresh[0]; s->r = fresh[1]; s->p = fresh[2]; s->sz = fresh[3]; s->nx = fresh[4];
    s->pv = fresh[5]; s->vtx = fresh[6]; s->fr = fresh[7]; s->aux = fresh[8]; s->lid = fresh[9];
    s->cap = cap;
    return 1;
}

int ml_alist_init(ml_alist *s, const ml_allocator *a, uint32_t cap, int with_aux)
{
    memset(s, 0, sizeof(*s));
    s->a = a;
    s->with_aux = with_aux;
    if (!grow(s, cap)) return 0;
    /* node 0: nil */
    s->l[0] = s->r[0] = s->p[0] = s->sz[0] = s->nx[0] = s->pv[0] = 0;
    s->vtx[0] = s->fr[0] = 0;
    if (with_aux) s->aux[0] = s->lid[0] = 0;
    s->count = 1;
    return 1;
}

void ml_alist_free(ml_alist *s)
{
    uint32_t *arr[NARR];
    int i;
    arrays(s, arr);
    for (i = 0; i < NARR; i++) ml_free(s->a, arr[i]);
    memset(s, 0, sizeof(*s));
}

uint32_t ml_alist_new(ml_alist *s, uint32_t vtx, uint32_t fr)
{
    uint32_t x;
    if (s->count == s->cap) {
        if (s->cap > 0x7FFFFFFFu || !grow(s, 2 * s->cap)) return 0;
    }
    x = s->count++;
    s->l[x] = s->r[x] = s->p[x] = 0;
    s->sz[x] = 1;
    s->nx[x] = s->pv[x] = x;
    s->vtx[x] = vtx;
    s->fr[x] = fr;
    if (s->with_aux) s->aux[x] = s->lid[x] = 0;
    return x;
}

static void update(ml_alist *s, uint32_t x) { s->sz[x] = s->sz[s->l[x]] + s->sz[s->r[x]] + 1; }

/* Rotates x above its parent. */
static void rotate(ml_alist *s, uint32_t x)
{
    uint32_t y = s->p[x], z = s->p[y];
    if (s->l[y] == x) {
        s->l[y] = s->r[x];
        if (s->r[x]) s->p[s->r[x]] = y;
        s->r[x] = y;
    } else {
        s->r[y] = s->l[x];
        if (s->l[x]) s->p[s->l[x]] = y;
        s->l[x] = y;
    }
    s->p[y] = x;
    s->p[x] = z;
    if (z) {
        if (s->l[z] == y) s->l[z] = x; else s->r[z] = x;
    }
    update(s, y);
    update(s, x);
}

static void splay(ml_alist *s, uint32_t x)
{
    while (s->p[x]) {
        uint32_t y = s->p[x], z = s->p[y];
        if (z) rotate(s, (s->l[z] == y) == (s->l[y] == x) ? y : x);
        rotate(s, x);
    }
}

uint32_t ml_alist_rank(ml_alist *s, uint32_t x)
{
    splay(s, x);
    return s->sz[s->l[x]];
}

uint32_t ml_alist_select(ml_alist *s, uint32_t root, uint32_t k)
{
    uint32_t x = root;
    for (;;) {
        uint32_t ls = s->sz[s->l[x]];
        if (k < ls) x = s->l[x];
        else if (k == ls) break;
        else { k -= ls + 1; x = s->r[x]; }
    }
    splay(s, x);
    return x;
}

uint32_t ml_alist_insert_after(ml_alist *s, uint32_t x, uint32_t y)
{
    uint32_t n;
    splay(s, x);
    s->l[y] = 0;
    s->r[y] = s->r[x];
    if (s->r[x]) s->p[s->r[x]] = y;
    s->p[y] = x;
    s->r[x] = y;
    update(s, y);
    update(s, x);
    n = s->nx[x];
    s->nx[x] = y; s->pv[y] = x;
    s->nx[y] = n; s->pv[n] = y;
    return x;
}

static uint32_t max_of(ml_alist *s, uint32_t root)
{
    while (s->r[root]) root = s->r[root];
    splay(s, root);
    return root;
}

uint32_t ml_alist_join(ml_alist *s, uint32_t a, uint32_t b)
{
    uint32_t m;
    if (!a) return b;
    if (!b) return a;
    m = max_of(s, a);
    s->r[m] = b;
    s->p[b] = m;
    update(s, m);
    return m;
}

uint32_t ml_alist_remove(ml_alist *s, uint32_t x)
{
    uint32_t L, R, pv, nx;
    splay(s, x);
    L = s->l[x];
    R = s->r[x];
    if (L) s->p[L] = 0;
    if (R) s->p[R] = 0;
    s->l[x] = s->r[x] = 0;
    s->sz[x] = 1;
    pv = s->pv[x]; nx = s->nx[x];
    s->nx[pv] = nx; s->pv[nx] = pv;
    s->nx[x] = s->pv[x] = x;
    return ml_alist_join(s, L, R);
}

uint32_t ml_alist_cut_before(ml_alist *s, uint32_t x, uint32_t *left)
{
    splay(s, x);
    *left = s->l[x];
    if (*left) {
        s->p[*left] = 0;
        s->l[x] = 0;
        update(s, x);
    }
    return x;
}

uint32_t ml_alist_to_front(ml_alist *s, uint32_t x)
{
    uint32_t left, root = ml_alist_cut_before(s, x, &left);
    if (!left) return root;
    root = ml_alist_join(s, root, left);
    splay(s, x);
    return x;
}

uint32_t ml_alist_root(const ml_alist *s, uint32_t x)
{
    while (s->p[x]) x = s->p[x];
    return x;
}
