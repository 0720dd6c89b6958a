#pragma once
/// \file executor.hpp
/// The threads a build runs on. A build asks for one thing: run a job on every worker at once
/// (Executor::run). The library's ThreadPool starts its threads once per build (or once per
/// program, if the caller keeps one); a renderer with its own pool passes an Executor of its
/// own through BuildOptions::executor, and the builder then starts no thread at all.

#include <algorithm>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "bvh/error.hpp"

namespace bvh {

/// A non-owning reference to a callable `void(std::size_t worker)`: what Executor::run takes,
/// with no allocation. Valid while the callable is (for a temporary: the call it is passed to).
class WorkerJob {
public:
    template <class F, class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, WorkerJob>>>
    WorkerJob(F&& f)
        : object_(const_cast<void*>(static_cast<const void*>(&f))),
          call_([](void* object, std::size_t worker) { (*static_cast<std::remove_reference_t<F>*>(object))(worker); }) {}
    void operator()(std::size_t worker) const { call_(object_, worker); }

private:
    void* object_;
    void (*call_)(void*, std::size_t);
};

/// Runs the parallel parts of a build. Called once per build phase, never per primitive.
class Executor {
public:
    virtual ~Executor() = default;
    /// Workers, the calling thread included (>= 1); the same for as long as a build runs.
    virtual std::size_t size() const = 0;
    /// Calls job(worker) once for each worker in [0, size()), concurrently or one after the
    /// other (the builder needs no two calls to overlap), and returns when every call has
    /// returned. If calls throw, rethrows one of the exceptions after all have returned.
    virtual void run(WorkerJob job) = 0;
};

/// All on the calling thread.
class SequentialExecutor final : public Executor {
public:
    std::size_t size() const override { return 1; }
    void run(WorkerJob job) override { job(0); }
};

/// `threads` workers: the caller and threads - 1 that start with the pool and wait for jobs.
/// One job at a time (run is not reentrant, nor called from two threads at once).
class ThreadPool final : public Executor {
public:
    explicit ThreadPool(std::size_t threads) : size_(std::max<std::size_t>(threads, 1)) {
        workers_.reserve(size_ - 1);
#if BVH_EXCEPTIONS
        try {
            for (std::size_t w = 1; w < size_; ++w) workers_.emplace_back([this, w] { serve(w); });
        } catch (...) {
            stop();
            throw;
        }
#else
        for (std::size_t w = 1; w < size_; ++w) workers_.emplace_back([this, w] { serve(w); });
#endif
    }
    ~ThreadPool() override { stop(); }
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;

    std::size_t size() const override { return size_; }

    void run(WorkerJob job) override {
        if (workers_.empty()) return job(0);
        failures_.assign(size_, nullptr);
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            job_ = &job;
            pending_ = workers_.size();
            ++generation_;
        }
        start_.notify_all();
        run_one(job, 0);
        {
            std::unique_lock<std::mutex> lock(mutex_);
            done_.wait(lock, [&] { return pending_ == 0; });
            job_ = nullptr;
        }
        for (auto& failure : failures_)
            if (failure) std::rethrow_exception(failure);
    }

private:
    void run_one(const WorkerJob& job, std::size_t worker) {
#if BVH_EXCEPTIONS
        try {
            job(worker);
        } catch (...) {
            failures_[worker] = std::current_exception();
        }
#else
        job(worker);
#endif
    }

    void serve(std::size_t worker) {
        std::size_t seen = 0;
        for (;;) {
            const WorkerJob* job;
            {
                std::unique_lock<std::mutex> lock(mutex_);
                start_.wait(lock, [&] { return stopping_ || generation_ != seen; });
                if (stopping_) return;
                seen = generation_;
                job = job_;
            }
            run_one(*job, worker);
            const std::lock_guard<std::mutex> lock(mutex_);
            if (--pending_ == 0) done_.notify_one();
        }
    }

    void stop() {
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            stopping_ = true;
        }
        start_.notify_all();
        for (auto& thread : workers_) thread.join();
        workers_.clear();
    }

    std::size_t size_;
    std::vector<std::thread> workers_;
    std::vector<std::exception_ptr> failures_;
    std::mutex mutex_;
    std::condition_variable start_, done_;
    const WorkerJob* job_ = nullptr;
    std::size_t pending_ = 0, generation_ = 0;
    bool stopping_ = false;
};

}  // namespace bvh
