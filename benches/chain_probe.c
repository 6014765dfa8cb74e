/* The floor under the pipeline's shape, with no Seeker and no iceoryx2: four processes (a source
 * and three stages, 12 µs of work in all) on absolute 60 Hz deadlines, each stage sleeping to LEAD µs
 * before its frame is due and then spinning on the previous stage's counter in shared memory.
 * benches/pipeline.sh runs it beside the pipeline, so both are measured on the same machine at
 * the same time. Build: cc -O2 -o chain_probe chain_probe.c. Run: ./chain_probe FIFO LEAD_US ORDER
 * (FIFO 1: SCHED_FIFO; ORDER 1: upstream stages at higher priority). */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>
#include <time.h>
#include <unistd.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <stdatomic.h>
#include <immintrin.h>
static inline int64_t now_ns(void){struct timespec t;clock_gettime(CLOCK_MONOTONIC,&t);return (int64_t)t.tv_sec*1000000000LL+t.tv_nsec;}
static void sleep_until(int64_t ns){struct timespec t={ns/1000000000LL, ns%1000000000LL};while(clock_nanosleep(CLOCK_MONOTONIC,TIMER_ABSTIME,&t,NULL));}
#define K 4  /* source + 3 downstream stages */
struct shm { _Atomic int64_t seq[K]; int64_t send_ns[K][700]; int64_t t0; };
static int cmp(const void*a,const void*b){int64_t x=*(int64_t*)a,y=*(int64_t*)b;return x<y?-1:x>y;}
static void busy(int64_t ns){int64_t e=now_ns()+ns; while(now_ns()<e) _mm_pause();}
int main(int argc,char**argv){
  int fifo=atoi(argv[1]); int64_t lead=atoll(argv[2])*1000; int order=argc>3?atoi(argv[3]):1; /* 1: upstream higher prio */
  const int N=600; const int64_t P=16666667;
  struct shm*s=mmap(NULL,sizeof(struct shm),PROT_READ|PROT_WRITE,MAP_SHARED|MAP_ANONYMOUS,-1,0);
  s->t0=now_ns()+300000000LL;
  for(int k=0;k<K;k++) atomic_store(&s->seq[k],0);
  pid_t pids[K];
  for(int k=0;k<K;k++){
    pid_t p=fork();
    if(p==0){
      prctl(PR_SET_TIMERSLACK,1UL,0,0,0);
      if(fifo){ struct sched_param sp={ .sched_priority = order? 60-k*5 : 40+k*5 }; sched_setscheduler(0,SCHED_FIFO,&sp); }
      for(int i=1;i<=N;i++){
        int64_t due=s->t0+i*P;
        if(k==0){ sleep_until(due); busy(3000); s->send_ns[0][i]=now_ns(); atomic_store_explicit(&s->seq[0],i,memory_order_release); }
        else {
          sleep_until(due-lead);
          int64_t give=due+2000000; /* spin budget 2 ms after due */
          while(atomic_load_explicit(&s->seq[k-1],memory_order_acquire)<i){ _mm_pause(); if(now_ns()>give){ sched_yield(); } }
          int64_t r=now_ns(); busy(k==2?2000:5000); s->send_ns[k][i]=now_ns(); atomic_store_explicit(&s->seq[k],i,memory_order_release);
          (void)r;
        }
      }
      _exit(0);
    }
    pids[k]=p;
  }
  for(int k=0;k<K;k++) waitpid(pids[k],NULL,0);
  int64_t e2e[700],hop[3][700];
  for(int i=1;i<=N;i++){ e2e[i-1]=s->send_ns[K-1][i]-s->send_ns[0][i]; }
  qsort(e2e,N,8,cmp);
  printf("fifo=%d lead=%lldus order=%d  source-publish -> last-stage-publish p50=%.1f p99=%.1f max=%.1f us (work in chain 12 us)\n",fifo,(long long)lead/1000,order,e2e[N/2]/1e3,e2e[N*99/100]/1e3,e2e[N-1]/1e3);
  return 0; }
