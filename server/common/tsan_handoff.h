// Tells ThreadSanitizer about the hand-offs gRPC makes between threads.
//
// gRPC's callback API runs a reactor's callbacks (OnReadDone, OnWriteDone,
// OnDone, ...) on its own threads, after the operation the reactor started
// (StartRead, StartWrite, Finish, ...) on another thread; gRPC orders the two
// through its completion queues. Debian's gRPC is not built with
// -fsanitize=thread, so TSan cannot see that order and reports every member a
// reactor touches on both sides (even const members set in its constructor).
// A reactor calls HandOff(this) before each operation it starts (and at the
// end of its constructor) and TakeOver(this) first thing in each callback:
// release and acquire on the reactor's address, the order gRPC guarantees. In
// any other build both are empty.
#ifndef LAMINATE_SERVER_COMMON_TSAN_HANDOFF_H_
#define LAMINATE_SERVER_COMMON_TSAN_HANDOFF_H_

namespace laminate::server {

#if defined(__SANITIZE_THREAD__)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
extern "C" void AnnotateIgnoreReadsBegin(const char* file, int line);
extern "C" void AnnotateIgnoreReadsEnd(const char* file, int line);
inline void HandOff(const void* reactor) { __tsan_release(const_cast<void*>(reactor)); }
inline void TakeOver(const void* reactor) { __tsan_acquire(const_cast<void*>(reactor)); }
#else
inline void HandOff(const void*) {}
inline void TakeOver(const void*) {}
#endif

// Streaming reactors start nothing on another thread
// (the pool's Open, a watch thread) until OnSendInitialMetadataDone, which
// gRPC calls only after it has bound the reactor
// (server/grpc/headers_first_reactor.h). An operation started
// earlier waits in gRPC's backlog and is replayed by gRPC's own set-up
// thread, which then serialises the first message with no order TSan can
// see against the reactor's next write of it (under TSan the unary calls'
// backlog replays showed up 29 times in one stage run).

// HandOff, then reactor->StartWrite(message). gRPC serialises the message
// inside StartWrite, after the HandOff, so the acquire in OnWriteDone does
// not cover those reads, and TSan reported the next message's Clear() (on
// another pool thread, after OnWriteDone) as racing with them. gRPC's
// contract orders them: the message is read before the write is started and
// must not change until OnWriteDone, which a reactor keeps (writing_ flags,
// one write at a time). So this thread's reads are not recorded while
// StartWrite runs; its writes still are.
template <class Reactor, class Message>
void StartWriteHandedOff(Reactor* reactor, const Message* message) {
  HandOff(reactor);
#if defined(__SANITIZE_THREAD__)
  AnnotateIgnoreReadsBegin(__FILE__, __LINE__);
#endif
  reactor->StartWrite(message);
#if defined(__SANITIZE_THREAD__)
  AnnotateIgnoreReadsEnd(__FILE__, __LINE__);
#endif
}

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_COMMON_TSAN_HANDOFF_H_
